// Times fmugen's generated functions and Pinocchio's C++ algorithms on the same random states.
//
// Usage: bench MODEL.txt [STATES] [ROUNDS] [GROUP]. GROUP is "dynamics" (default: M, S, g, ID,
// FD) or "derivatives" (their derivatives and the regressors, derivatives.hpp). MODEL.txt (written by bench/runtime/run.py)
// holds the model as Pinocchio joints and inertias; the generated functions of each fmugen
// variant and Pinocchio's CasADi-generated functions come linked in through glue.c (variants.h).
// A model may start with a free-flyer (a floating base): q then has model.nq entries, its
// quaternion drawn uniformly on the unit sphere; a variant whose S is NULL has no S task.
// This file does not depend on the model, so it is compiled once. Every (function,
// implementation) pair is timed in each round, in a shuffled order, one pass over all states
// per round. Prints, per pair, the median time per call in microseconds over the rounds, the
// error of forward dynamics against Pinocchio's aba in long double, and the largest relative
// difference between each result and Pinocchio's
// results (they must agree: same model, same states; fmugen's friction, which Pinocchio's
// algorithms do not have, is taken out for the comparison, not for the timing).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/multibody/joint.hpp>

#include "model_text.hpp"
#include "variants.h"

namespace pin = pinocchio;

static volatile double sink;

// median over `reps` repetitions of the time per call, looping over all states
[[maybe_unused]] static double median_us(int reps, int n_states, const std::function<void(int)> &call)
{
    std::vector<double> t;
    for (int i = 0; i < n_states; ++i) call(i);  // warm up
    for (int r = 0; r < reps; ++r) {
        auto t0 = std::chrono::steady_clock::now();
        for (int i = 0; i < n_states; ++i) call(i);
        auto t1 = std::chrono::steady_clock::now();
        t.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / n_states);
    }
    std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
    return t[t.size() / 2];
}

struct Task {
    std::string fn, impl;
    std::function<void(int)> call;
    std::vector<double> t;
    double diff, fd_err;
};

#include "derivatives.hpp"

static double rel_diff(const double *a, const double *b, int n)
{
    double d = 0, s = 1;
    for (int i = 0; i < n; ++i) {
        d = std::max(d, std::fabs(a[i] - b[i]));
        s = std::max(s, std::fabs(b[i]));
    }
    return d / s;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s MODEL.txt [STATES] [REPETITIONS]\n", argv[0]);
        return 2;
    }
    const int n_states = argc > 2 ? std::atoi(argv[2]) : 1000;
    const int reps = argc > 3 ? std::atoi(argv[3]) : 51;
    pin::Model model;
    if (!read_model_text(argv[1], model)) {
        return 2;
    }
    pin::Data data(model);
    const int n = model.nv;

    std::mt19937 rng(42);
    std::uniform_real_distribution<double> angle(-3.14159, 3.14159), rate(-2.0, 2.0), acc(-3.0, 3.0);
    std::normal_distribution<double> normal;
    std::vector<Eigen::VectorXd> q(n_states), v(n_states), a(n_states), tau(n_states);
    for (int i = 0; i < n_states; ++i) {
        q[i].resize(model.nq); v[i].resize(n); a[i].resize(n); tau[i].resize(n);
        for (int k = 0; k < model.nq; ++k) q[i][k] = angle(rng);
        for (int j = 1; j < model.njoints; ++j) {
            if (model.joints[j].nq() != 7) continue;  // a free-flyer: position, unit quaternion (x y z w)
            Eigen::Vector4d quat(normal(rng), normal(rng), normal(rng), normal(rng));
            q[i].segment<4>(model.joints[j].idx_q() + 3) = quat.normalized();
        }
        for (int k = 0; k < n; ++k) {
            v[i][k] = rate(rng); a[i][k] = acc(rng); tau[i][k] = 10 * acc(rng);
        }
    }
    std::vector<double> out(n * n), ref(n * n);
    std::printf("# states %d, rounds %d, dof %d\n", n_states, reps, n);
    std::printf("%-8s %-12s %12s %12s %12s\n", "function", "variant", "median_us", "max_rel_diff", "fd_err_ld");

    // the reference of forward dynamics in long double: Pinocchio's aba on the cast model
    typedef pin::ModelTpl<long double> ModelLD;
    ModelLD model_ld = model.cast<long double>();
    pin::DataTpl<long double> data_ld(model_ld);
    const int n_check = std::min(n_states, 50);
    auto fd_error = [&](int i, const double *qdd, const double *f) {
        Eigen::Matrix<long double, Eigen::Dynamic, 1> u = tau[i].cast<long double>();
        if (f) for (int k = 0; k < n; ++k) u[k] -= f[k];
        pin::aba(model_ld, data_ld, q[i].cast<long double>(), v[i].cast<long double>(), u);
        long double d = 0, s = 1;
        for (int k = 0; k < n; ++k) {
            d = std::max(d, std::fabs((long double)qdd[k] - data_ld.ddq[k]));
            s = std::max(s, std::fabs(data_ld.ddq[k]));
        }
        return (double)(d / s);
    };

    std::vector<Task> tasks;
    const std::string group = argc > 4 ? argv[4] : "dynamics";
    if (group == "derivatives") add_derivative_tasks(model, data, q, v, a, tau, tasks);
    else if (group != "dynamics") {
        std::fprintf(stderr, "unknown group %s\n", group.c_str());
        return 2;
    }
    const bool dynamics = group == "dynamics";
    // Pinocchio's C++ library
    if (dynamics) {
        double e = 0;
        for (int i = 0; i < n_check; ++i) { pin::aba(model, data, q[i], v[i], tau[i]); e = std::max(e, fd_error(i, data.ddq.data(), nullptr)); }
        tasks.push_back({"M", "pinocchio", [&](int i) { pin::crba(model, data, q[i]); sink = data.M(0, 0); }, {}, -1, -1});
        tasks.push_back({"S", "pinocchio", [&](int i) { pin::computeCoriolisMatrix(model, data, q[i], v[i]); sink = data.C(0, 0); }, {}, -1, -1});
        tasks.push_back({"g", "pinocchio", [&](int i) { pin::computeGeneralizedGravity(model, data, q[i]); sink = data.g[0]; }, {}, -1, -1});
        tasks.push_back({"ID", "pinocchio", [&](int i) { pin::rnea(model, data, q[i], v[i], a[i]); sink = data.tau[0]; }, {}, -1, -1});
        tasks.push_back({"FD", "pinocchio", [&](int i) { pin::aba(model, data, q[i], v[i], tau[i]); sink = data.ddq[0]; }, {}, -1, e});
    }
    // Pinocchio generated through CasADi
    std::vector<std::vector<long long>> iws;
    std::vector<std::vector<double>> ws;
    for (int ci = 0; dynamics && ci < N_CASADI_VARIANTS; ++ci) {
        const CasadiVariant &cv = CASADI_VARIANTS[ci];
        const char *names[5] = {"M", "S", "g", "ID", "FD"};
        for (int f = 0; f < 5; ++f) {
            long long sa, sr, si, sw;
            cv.work[f](&sa, &sr, &si, &sw);
            iws.emplace_back(std::max(si, 1LL));
            ws.emplace_back(std::max(sw, 1LL));
        }
        for (int f = 0; f < 5; ++f) {
            long long *iw = iws[iws.size() - 5 + f].data();
            double *w = ws[ws.size() - 5 + f].data();
            CasadiEval ev = cv.eval[f];
            auto call = [&, ev, iw, w, f](int i) {
                const double *arg[3] = {q[i].data(), v[i].data(), f == 4 ? tau[i].data() : a[i].data()};
                double *res[1] = {out.data()};
                ev(arg, res, iw, w, 0);
                sink = out[0];
            };
            // agreement with Pinocchio's library
            double d = 0, e = -1;
            for (int i = 0; i < n_check; ++i) {
                call(i);
                if (f == 0) {
                    pin::crba(model, data, q[i]);
                    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
                    d = std::max(d, rel_diff(out.data(), data.M.data(), n * n));
                } else if (f == 1) {
                    pin::computeCoriolisMatrix(model, data, q[i], v[i]);
                    d = std::max(d, rel_diff(out.data(), data.C.data(), n * n));
                } else if (f == 2) {
                    pin::computeGeneralizedGravity(model, data, q[i]);
                    d = std::max(d, rel_diff(out.data(), data.g.data(), n));
                } else if (f == 3) {
                    pin::rnea(model, data, q[i], v[i], a[i]);
                    d = std::max(d, rel_diff(out.data(), data.tau.data(), n));
                } else {
                    pin::aba(model, data, q[i], v[i], tau[i]);
                    d = std::max(d, rel_diff(out.data(), data.ddq.data(), n));
                    e = std::max(e, fd_error(i, out.data(), nullptr));
                }
            }
            tasks.push_back({names[f], cv.name, call, {}, d, e});
        }
    }
    // fmugen
    std::vector<std::vector<double>> params;
    for (int vi = 0; vi < N_VARIANTS; ++vi) params.emplace_back(std::max(VARIANTS[vi].nw, 1));
    for (int vi = 0; dynamics && vi < N_VARIANTS; ++vi) {
        const Variant &var = VARIANTS[vi];
        var.defaults(params[vi].data());
        var.prepare(params[vi].data());
        double *P = params[vi].data();
        double dM = 0, dS = var.S ? 0 : -1, dg = 0, dID = 0, dFD = 0, eFD = 0;  // var.S NULL: not generated
        for (int i = 0; i < n_check; ++i) {
            pin::crba(model, data, q[i]);
            data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
            var.M(P, q[i].data(), out.data());
            Eigen::MatrixXd Mt = data.M.transpose();  // row-major view
            dM = std::max(dM, rel_diff(out.data(), Mt.data(), n * n));
            if (var.S) {
                pin::computeCoriolisMatrix(model, data, q[i], v[i]);
                Eigen::MatrixXd Ct = data.C.transpose();
                var.S(P, q[i].data(), v[i].data(), out.data());
                dS = std::max(dS, rel_diff(out.data(), Ct.data(), n * n));
            }
            pin::computeGeneralizedGravity(model, data, q[i]);
            var.g(P, q[i].data(), out.data());
            dg = std::max(dg, rel_diff(out.data(), data.g.data(), n));
            // fmugen's model may have friction f (M qdd + c + g + f = u); Pinocchio's has none
            std::vector<double> f(n);
            var.friction(P, q[i].data(), v[i].data(), f.data());
            pin::rnea(model, data, q[i], v[i], a[i]);
            var.ID(P, q[i].data(), v[i].data(), a[i].data(), out.data());
            for (int k = 0; k < n; ++k) out[k] -= f[k];
            dID = std::max(dID, rel_diff(out.data(), data.tau.data(), n));
            Eigen::VectorXd u = tau[i];
            for (int k = 0; k < n; ++k) u[k] -= f[k];
            pin::aba(model, data, q[i], v[i], u);
            var.FD(P, q[i].data(), v[i].data(), tau[i].data(), out.data());
            dFD = std::max(dFD, rel_diff(out.data(), data.ddq.data(), n));
            eFD = std::max(eFD, fd_error(i, out.data(), f.data()));
        }
        tasks.push_back({"M", var.name, [&, P, var](int i) { var.M(P, q[i].data(), out.data()); sink = out[0]; }, {}, dM, -1});
        if (var.S) tasks.push_back({"S", var.name, [&, P, var](int i) { var.S(P, q[i].data(), v[i].data(), out.data()); sink = out[0]; }, {}, dS, -1});
        tasks.push_back({"g", var.name, [&, P, var](int i) { var.g(P, q[i].data(), out.data()); sink = out[0]; }, {}, dg, -1});
        tasks.push_back({"ID", var.name, [&, P, var](int i) { var.ID(P, q[i].data(), v[i].data(), a[i].data(), out.data()); sink = out[0]; }, {}, dID, -1});
        tasks.push_back({"FD", var.name, [&, P, var](int i) { var.FD(P, q[i].data(), v[i].data(), tau[i].data(), out.data()); sink = out[0]; }, {}, dFD, eFD});
    }

    // interleaved: every round times one pass over all states of every task, in a shuffled order
    std::vector<int> order(tasks.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = (int)k;
    for (auto &t : tasks) for (int i = 0; i < n_states; ++i) t.call(i);  // warm up
    for (int r = 0; r < reps; ++r) {
        std::shuffle(order.begin(), order.end(), rng);
        for (int k : order) {
            Task &t = tasks[k];
            auto t0 = std::chrono::steady_clock::now();
            for (int i = 0; i < n_states; ++i) t.call(i);
            auto t1 = std::chrono::steady_clock::now();
            t.t.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / n_states);
        }
    }
    for (auto &t : tasks) {
        std::nth_element(t.t.begin(), t.t.begin() + t.t.size() / 2, t.t.end());
        char d[32] = "-", e[32] = "-";
        if (t.diff >= 0) std::snprintf(d, sizeof d, "%.2e", t.diff);
        if (t.fd_err >= 0) std::snprintf(e, sizeof e, "%.2e", t.fd_err);
        std::printf("%-8s %-12s %12.4f %12s %12s\n", t.fn.c_str(), t.impl.c_str(), t.t[t.t.size() / 2], d, e);
    }
    return 0;
}
