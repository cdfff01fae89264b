// Pinocchio's own code generation, the anchor for fmugen's generated C: Pinocchio's algorithms
// run on casadi::SX scalars (pinocchio/autodiff/casadi.hpp) and CasADi's CodeGenerator prints
// them as straight-line C.
//
// Usage: casadi_gen MODEL.txt OUT.c PREFIX CSE(0|1). MODEL.txt is bench/runtime/run.py's model
// (the format bench.cpp reads). Writes OUT.c with five functions in CasADi's calling convention
// (PREFIX_M, PREFIX_S, PREFIX_g, PREFIX_ID, PREFIX_FD and their PREFIX_*_work; q has model.nq
// entries, the quaternion of a free-flyer as stored, not normalised):
//   M  = crba(q), symmetrised          (column-major n x n)
//   S  = computeCoriolisMatrix(q, v)   (column-major n x n)
//   g  = computeGeneralizedGravity(q)
//   ID = rnea(q, v, a)
//   FD = aba(q, v, tau)                (default LOCAL convention)
// All with the model's armature; no friction (Pinocchio has none). CSE=1 builds each
// casadi::Function with CasADi's "cse" option.
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/multibody/joint.hpp>

#include "model_text.hpp"

namespace pin = pinocchio;
using SX = casadi::SX;

static SX to_sx(const Eigen::Matrix<SX, Eigen::Dynamic, Eigen::Dynamic> &m)
{
    SX out = SX::zeros(m.rows(), m.cols());
    for (Eigen::Index i = 0; i < m.rows(); ++i)
        for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = m(i, j);
    return out;
}

int main(int argc, char **argv)
{
    if (argc < 5) {
        std::fprintf(stderr, "usage: %s MODEL.txt OUT.c PREFIX CSE\n", argv[0]);
        return 2;
    }
    const std::string prefix = argv[3];
    const bool cse = std::atoi(argv[4]) != 0;
    pin::Model model;
    if (!read_model_text(argv[1], model)) {
        return 2;
    }
    const int n = model.nv, nq = model.nq;  // nq = n + 1 with a free-flyer (its quaternion)

    typedef pin::ModelTpl<SX> ADModel;
    typedef ADModel::Data ADData;
    ADModel ad_model = model.cast<SX>();
    SX cq = SX::sym("q", nq), cv = SX::sym("v", n), ca = SX::sym("a", n);
    ADModel::ConfigVectorType q(nq);
    ADModel::TangentVectorType v(n), a(n);
    for (int k = 0; k < nq; ++k) q[k] = cq(k);
    for (int k = 0; k < n; ++k) { v[k] = cv(k); a[k] = ca(k); }

    casadi::Dict opts;
    if (cse) opts["cse"] = true;
    std::vector<casadi::Function> fns;
    {
        ADData d(ad_model);
        pin::crba(ad_model, d, q);
        d.M.triangularView<Eigen::StrictlyLower>() = d.M.transpose().triangularView<Eigen::StrictlyLower>();
        fns.emplace_back(prefix + "_M", std::vector<SX>{cq}, std::vector<SX>{to_sx(d.M)}, opts);
    }
    {
        ADData d(ad_model);
        pin::computeCoriolisMatrix(ad_model, d, q, v);
        fns.emplace_back(prefix + "_S", std::vector<SX>{cq, cv}, std::vector<SX>{to_sx(d.C)}, opts);
    }
    {
        ADData d(ad_model);
        pin::computeGeneralizedGravity(ad_model, d, q);
        fns.emplace_back(prefix + "_g", std::vector<SX>{cq}, std::vector<SX>{to_sx(d.g)}, opts);
    }
    {
        ADData d(ad_model);
        pin::rnea(ad_model, d, q, v, a);
        fns.emplace_back(prefix + "_ID", std::vector<SX>{cq, cv, ca}, std::vector<SX>{to_sx(d.tau)}, opts);
    }
    {
        ADData d(ad_model);
        pin::aba(ad_model, d, q, v, a);  // a plays tau here
        fns.emplace_back(prefix + "_FD", std::vector<SX>{cq, cv, ca}, std::vector<SX>{to_sx(d.ddq)}, opts);
    }
    std::string path = argv[2];
    std::string dir = path.substr(0, path.find_last_of('/') + 1), file = path.substr(path.find_last_of('/') + 1);
    casadi::CodeGenerator gen(file, casadi::Dict{{"with_header", false}, {"casadi_int", "long long int"}});
    for (auto &f : fns) {
        gen.add(f);
        std::fprintf(stdout, "%s ops %lld\n", f.name().c_str(), (long long)f.n_nodes());
    }
    gen.generate(dir);
    return 0;
}
