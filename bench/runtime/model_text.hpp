// model_text.hpp - the model text that bench/runtime/run.py writes (model.txt) read into a
// Pinocchio model, for bench.cpp and casadi_gen.cpp. Per joint: parent kind R(9, row-major)
// p(3) mass com(3) Ic(xx yy zz xy xz yz) armature; then the gravity vector. kind 0 is a
// revolute joint about z (RZ), 1 a prismatic one along z (PZ), 2 a free-flyer (a floating base:
// the first line, parent -1, its body the base's; its armature is ignored).
#ifndef FMUGEN_BENCH_MODEL_TEXT_HPP
#define FMUGEN_BENCH_MODEL_TEXT_HPP

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <pinocchio/multibody/joint.hpp>
#include <pinocchio/algorithm/model.hpp>

// Reads `path` into `model`; false (with a message on stderr) if it cannot.
inline bool read_model_text(const char *path, pinocchio::Model &model)
{
    std::ifstream in(path);
    int nj = 0;
    in >> nj;
    std::vector<double> armature(nj > 0 ? nj : 0);
    for (int j = 0; j < nj; ++j) {
        int parent, kind;
        double r[9], p[3], m, c[3], ic[6];
        in >> parent >> kind;
        for (double &x : r) in >> x;
        for (double &x : p) in >> x;
        in >> m;
        for (double &x : c) in >> x;
        for (double &x : ic) in >> x;
        in >> armature[j];
        Eigen::Matrix3d R;
        R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
        pinocchio::SE3 placement(R, Eigen::Vector3d(p[0], p[1], p[2]));
        std::string name = "j" + std::to_string(j);
        pinocchio::JointIndex id =
            kind == 0 ? model.addJoint(parent + 1, pinocchio::JointModelRZ(), placement, name)
            : kind == 1 ? model.addJoint(parent + 1, pinocchio::JointModelPZ(), placement, name)
                        : model.addJoint(parent + 1, pinocchio::JointModelFreeFlyer(), placement, name);
        Eigen::Matrix3d I;
        I << ic[0], ic[3], ic[4], ic[3], ic[1], ic[5], ic[4], ic[5], ic[2];
        model.appendBodyToJoint(id, pinocchio::Inertia(m, Eigen::Vector3d(c[0], c[1], c[2]), I));
    }
    double gravity[3];
    for (double &x : gravity) in >> x;
    if (!in) {
        std::fprintf(stderr, "%s: cannot read the model\n", path);
        return false;
    }
    for (int j = 0; j < nj; ++j)
        if (model.joints[j + 1].nv() == 1) model.armature[model.joints[j + 1].idx_v()] = armature[j];
    model.gravity.linear(Eigen::Vector3d(gravity[0], gravity[1], gravity[2]));
    return true;
}

#endif
