// The derivative and regressor tasks of the runtime benchmark (bench.cpp, group "derivatives").
//
// Pinocchio's C++ library: computeRNEADerivatives (dtau_dq, dtau_dv; data.M as a by-product),
// computeABADerivatives (ddq_dq, ddq_dv and the upper triangle of Minv; it runs aba itself) and
// computeJointTorqueRegressor (n x 10 per body: m, mc, I about the joint frame; no rotor or
// friction columns). fmugen's generated C: <name>_inverse_dynamics_derivatives,
// _forward_dynamics_derivatives (dqdd_du = M^-1 for the generalized forces), _regressor and
// _base_regressor, friction included (Pinocchio's model has none; its armature is fmugen's rotor
// inertia).
//
// The check before timing, on every timed state: fmugen's friction Jacobians Fq, Fv are the
// difference of the parameterised build's inverse dynamics derivatives at the default parameters
// and with the friction parameters zeroed. Then for every build
//   dtau_dx = Pinocchio's dtau_dx + Fx,   dqdd_dx + Minv Fx = Pinocchio's ddq_dx (at tau - f),
//   dqdd_du = Minv,   Y's body columns = Pinocchio's regressor, Yb = Y's independent columns,
// and for the parameterised build with the friction zeroed, directly against Pinocchio.
#include <memory>

#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>

typedef Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> RowMatrix;

// max |a - b| / max(1, max |b|) of two matrices of the same shape
static double matrix_diff(const RowMatrix &a, const Eigen::MatrixXd &b)
{
    double s = std::max(1.0, b.cwiseAbs().maxCoeff());
    return (a - b).cwiseAbs().maxCoeff() / s;
}

struct DerivativeBuffers {
    RowMatrix dq, dv, du, Y, Yb;
};

static void add_derivative_tasks(const pin::Model &model, pin::Data &data, const std::vector<Eigen::VectorXd> &q,
                                 const std::vector<Eigen::VectorXd> &v, const std::vector<Eigen::VectorXd> &a,
                                 const std::vector<Eigen::VectorXd> &tau, std::vector<Task> &tasks)
{
    const int n = model.nv, n_states = (int)q.size();
    std::vector<std::vector<double>> params, zeroed;
    std::vector<std::shared_ptr<DerivativeBuffers>> buf;
    int ref = -1;  // the build with parameters, whose friction Jacobians serve every build
    for (int vi = 0; vi < N_VARIANTS; ++vi) {
        const Variant &var = VARIANTS[vi];
        params.emplace_back(std::max(var.nw, 1));
        var.defaults(params.back().data());
        var.prepare(params.back().data());
        zeroed.push_back(params.back());
        for (int k = 0; k < var.n_friction; ++k) zeroed.back()[var.friction_parameters[k]] = 0.0;
        var.prepare(zeroed.back().data());
        if (ref < 0 && var.np > 0) ref = vi;
        auto b = std::make_shared<DerivativeBuffers>();
        b->dq.resize(n, n); b->dv.resize(n, n); b->du.resize(n, var.nu); b->Y.resize(n, var.nY); b->Yb.resize(n, var.nYb);
        buf.push_back(b);
    }
    std::vector<double> d_id(N_VARIANTS, 0), d_fd(N_VARIANTS, 0), d_y(N_VARIANTS, 0), d_yb(N_VARIANTS, 0);
    RowMatrix Fq = RowMatrix::Zero(n, n), Fv = RowMatrix::Zero(n, n), X(n, n), Z(n, n);
    std::vector<double> f(n, 0.0);
    for (int i = 0; i < n_states; ++i) {
        pin::computeRNEADerivatives(model, data, q[i], v[i], a[i]);
        Eigen::MatrixXd Dq = data.dtau_dq, Dv = data.dtau_dv;
        if (ref >= 0) {
            const Variant &r = VARIANTS[ref];
            r.friction(params[ref].data(), q[i].data(), v[i].data(), f.data());
            r.IDd(params[ref].data(), q[i].data(), v[i].data(), a[i].data(), Fq.data(), Fv.data());
            r.IDd(zeroed[ref].data(), q[i].data(), v[i].data(), a[i].data(), X.data(), Z.data());
            d_id[ref] = std::max({d_id[ref], matrix_diff(X, Dq), matrix_diff(Z, Dv)});
            Fq -= X;
            Fv -= Z;
        }
        Eigen::VectorXd u = tau[i];
        for (int k = 0; k < n; ++k) u[k] -= f[k];
        pin::computeABADerivatives(model, data, q[i], v[i], u);
        data.Minv.triangularView<Eigen::StrictlyLower>() = data.Minv.transpose().triangularView<Eigen::StrictlyLower>();
        Eigen::MatrixXd Aq = data.ddq_dq, Av = data.ddq_dv, Minv = data.Minv;
        Eigen::MatrixXd R = pin::computeJointTorqueRegressor(model, data, q[i], v[i], a[i]);
        for (int vi = 0; vi < N_VARIANTS; ++vi) {
            const Variant &var = VARIANTS[vi];
            DerivativeBuffers &b = *buf[vi];
            const double *P = params[vi].data();
            var.IDd(P, q[i].data(), v[i].data(), a[i].data(), b.dq.data(), b.dv.data());
            d_id[vi] = std::max({d_id[vi], matrix_diff(b.dq, Dq + Eigen::MatrixXd(Fq)), matrix_diff(b.dv, Dv + Eigen::MatrixXd(Fv))});
            var.FDd(P, q[i].data(), v[i].data(), tau[i].data(), b.dq.data(), b.dv.data(), b.du.data());
            d_fd[vi] = std::max({d_fd[vi], matrix_diff(b.dq + Minv * Fq, Aq), matrix_diff(b.dv + Minv * Fv, Av),
                                 matrix_diff(b.du.leftCols(n), Minv)});
            if (vi == ref) {  // without friction, directly against Pinocchio (at u = tau - f)
                var.FDd(zeroed[vi].data(), q[i].data(), v[i].data(), u.data(), b.dq.data(), b.dv.data(), b.du.data());
                d_fd[vi] = std::max({d_fd[vi], matrix_diff(b.dq, Aq), matrix_diff(b.dv, Av),
                                     matrix_diff(b.du.leftCols(n), Minv)});
            }
            var.Y(P, q[i].data(), v[i].data(), a[i].data(), b.Y.data());
            Eigen::MatrixXd body(n, R.cols());
            for (int c = 0; c < R.cols(); ++c) body.col(c) = b.Y.col(var.pin_columns[c]);
            d_y[vi] = std::max(d_y[vi], matrix_diff(RowMatrix(body), R));
            var.Yb(P, q[i].data(), v[i].data(), a[i].data(), b.Yb.data());
            Eigen::MatrixXd picked(n, var.nYb);
            for (int c = 0; c < var.nYb; ++c) picked.col(c) = b.Y.col(var.base_columns[c]);
            d_yb[vi] = std::max(d_yb[vi], matrix_diff(b.Yb, picked));
        }
    }
    tasks.push_back({"IDd", "pinocchio", [&](int i) { pin::computeRNEADerivatives(model, data, q[i], v[i], a[i]); sink = data.dtau_dq(0, 0); }, {}, -1, -1});
    tasks.push_back({"FDd", "pinocchio", [&](int i) { pin::computeABADerivatives(model, data, q[i], v[i], tau[i]); sink = data.ddq_dq(0, 0); }, {}, -1, -1});
    tasks.push_back({"Y", "pinocchio", [&](int i) { sink = pin::computeJointTorqueRegressor(model, data, q[i], v[i], a[i])(0, 0); }, {}, -1, -1});
    for (int vi = 0; vi < N_VARIANTS; ++vi) {
        const Variant var = VARIANTS[vi];
        std::shared_ptr<DerivativeBuffers> b = buf[vi];
        auto pv = std::make_shared<std::vector<double>>(params[vi]);
        const double *P = pv->data();
        tasks.push_back({"IDd", var.name, [&q, &v, &a, var, b, pv, P](int i) { var.IDd(P, q[i].data(), v[i].data(), a[i].data(), b->dq.data(), b->dv.data()); sink = b->dq(0, 0); }, {}, d_id[vi], -1});
        tasks.push_back({"FDd", var.name, [&q, &v, &tau, var, b, pv, P](int i) { var.FDd(P, q[i].data(), v[i].data(), tau[i].data(), b->dq.data(), b->dv.data(), b->du.data()); sink = b->dq(0, 0); }, {}, d_fd[vi], -1});
        tasks.push_back({"Y", var.name, [&q, &v, &a, var, b, pv, P](int i) { var.Y(P, q[i].data(), v[i].data(), a[i].data(), b->Y.data()); sink = b->Y(0, 0); }, {}, d_y[vi], -1});
        tasks.push_back({"Yb", var.name, [&q, &v, &a, var, b, pv, P](int i) { var.Yb(P, q[i].data(), v[i].data(), a[i].data(), b->Yb.data()); sink = b->Yb(0, 0); }, {}, d_yb[vi], -1});
    }
}
