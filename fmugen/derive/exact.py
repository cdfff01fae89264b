"""Exact evaluation of tape expressions at rational states, as polynomials in chosen parameters.

Input: a :class:`~fmugen.derive.tape.Tape`, expressions on it and exact values for its free
symbols. Output: the expressions' values as elements of ``QQ[params]`` (polynomials with
rational coefficients in the parameters kept symbolic, numbers when there are none).

Every angle is given by a rational point of the unit circle, ``cos q = (1 - t^2) / (1 + t^2)``,
``sin q = 2 t / (1 + t^2)`` with ``t`` rational, so ``sin`` and ``cos`` of an integer
combination of the angles are exact rationals (by the angle-sum formula, as a product of
Gaussian rationals). A SymPy ``Float`` is read as the shortest decimal that gives the same
double (``0.4318`` is ``2159/5000``, the file's literal), so products of lengths stay exact.
``tanh`` (of the Coulomb columns, alone in their columns and transcendental in ``qd``) gets
an arbitrary rational per sample and argument, which keeps every linear dependency between
the other columns. Any other node (a power with a symbolic base below zero, a square root, the
sine of a parameter) raises :class:`NotExact`.
"""
from __future__ import annotations

import random
from collections.abc import Sequence

import sympy as sp
from sympy import QQ
from sympy.polys.rings import PolyElement, PolyRing, ring

from .tape import Tape, TapeSymbol


class NotExact(Exception):
    """The expressions contain a node this evaluator cannot give an exact value."""


def rational(x: sp.Number) -> QQ:
    """An exact SymPy number as a rational; a ``Float`` as the shortest decimal of its double."""
    if isinstance(x, sp.Float):
        x = sp.Rational(repr(float(x)))
    if not isinstance(x, sp.Rational):
        raise NotExact(f"the number {x} is not rational")
    return QQ(int(x.p), int(x.q))


def circle_point(rng: random.Random) -> tuple[QQ, QQ]:
    """``(cos, sin)`` of a random angle with rational cosine and sine (small numerators)."""
    t = QQ(rng.choice([-1, 1]) * rng.randint(1, 9), rng.randint(1, 9))
    return (1 - t * t) / (1 + t * t), 2 * t / (1 + t * t)


class Evaluator:
    """Evaluates expressions of one tape exactly, one state (sample) at a time.

    Parameters
    ----------
    tape
        The tape the expressions are recorded on.
    kept
        The parameters kept symbolic: the generators of the polynomial ring.
    """

    def __init__(self, tape: Tape, kept: Sequence[sp.Symbol] = ()) -> None:
        self.tape = tape
        self.kept = tuple(kept)
        self.ring: PolyRing = ring(list(self.kept), QQ)[0]

    def sample(self, exprs: Sequence[sp.Expr], angles: dict[sp.Symbol, tuple[QQ, QQ]],
               values: dict[sp.Symbol, QQ], seed: int = 0) -> list[PolyElement]:
        """The expressions at one state.

        Parameters
        ----------
        exprs
            Expressions of tape entries and of the symbols in ``angles`` and ``values``.
        angles
            Per angle symbol ``(cos, sin)``, a rational point of the unit circle.
        values
            Exact values of the other symbols (velocities, accelerations, fixed parameters).
        seed
            Seed of the arbitrary values given to ``tanh``.
        """
        env: dict[sp.Basic, PolyElement] = {s: self.ring(v) for s, v in values.items()}
        env.update({g: self.ring.gens[k] for k, g in enumerate(self.kept)})
        ctx = (env, angles, random.Random(seed), {})
        for i in self.tape.closure(list(exprs)):
            symbol, expr = self.tape.entries[i]
            env[symbol] = self._value(sp.sympify(expr), ctx)
        return [self._value(sp.sympify(e), ctx) for e in exprs]

    def _value(self, e: sp.Basic, ctx) -> PolyElement:
        env, angles, rng, cache = ctx
        if e in env:
            return env[e]
        if e in cache:
            return cache[e]
        R = self.ring
        if isinstance(e, TapeSymbol) or e.is_Symbol:
            raise NotExact(f"no exact value for {e}")
        if e.is_Number:
            v = R(rational(e))
        elif e.is_Add:
            v = R.zero
            for a in e.args:
                v = v + self._value(a, ctx)
        elif e.is_Mul:
            v = R.one
            for a in e.args:
                v = v * self._value(a, ctx)
        elif e.is_Pow and e.exp.is_Integer:
            b, k = self._value(e.base, ctx), int(e.exp)
            if k < 0:
                if not b.is_ground or b == 0:
                    raise NotExact(f"division by a non-constant in {e}")
                b, k = R(1 / b.LC), -k
            v = b ** k
        elif isinstance(e, (sp.sin, sp.cos)):
            c, s = self._angle(e.args[0], angles)
            v = R(c if isinstance(e, sp.cos) else s)
        elif isinstance(e, sp.tanh):
            v = R(QQ(rng.randint(-99, 99), 100))
        else:
            raise NotExact(f"no exact value for {type(e).__name__}: {e}")
        cache[e] = v
        return v

    @staticmethod
    def _angle(arg: sp.Expr, angles: dict) -> tuple[QQ, QQ]:
        """``(cos, sin)`` of an integer combination of the angles (plus a multiple of pi/2)."""
        re, im = QQ(1), QQ(0)
        for term, k in sp.expand(arg).as_coefficients_dict().items():
            if term in angles and k.is_Integer:
                c, s = angles[term]
                if k < 0:
                    s = -s
                for _ in range(abs(int(k))):
                    re, im = re * c - im * s, re * s + im * c
            elif term is sp.pi and (2 * k).is_Integer:
                for _ in range(int(2 * k) % 4):
                    re, im = -im, re
            else:
                raise NotExact(f"no exact angle for {arg}")
        return re, im


__all__ = ["Evaluator", "NotExact", "circle_point", "rational"]
