/* fmugen_model.c - evaluation of the generated model (fmugen_model_config.h
 * and <name>_dynamics.c) for the runtime core: start values, the
 * integrator items, the energies T, U, E and the state derivatives
 * dx/dt = [dq/dt, forward_dynamics(p, q, qd, u)] (dq/dt = qd, or a floating
 * base's quaternion kinematics), with a failure or a non-finite value reported
 * by name; a floating base's quaternion renormalised, and its outputs: the
 * base's position, unit quaternion, roll-pitch-yaw and world-frame velocities,
 * the centre of mass and the centroidal momentum (the generated
 * <name>_center_of_mass and _centroidal_momentum) into the slots the variable
 * table gives them (fmugen/fmu/variables.py, BASE_OUTPUTS: each group at
 * FMUGEN_SLOT_<group>). Interface in fmugen_core.h. */
#include <math.h>
#include <string.h>

#include "fmugen_core.h"

const char *fmugen_nonfinite_word(double x)
{
    if (isnan(x)) {
        return "NaN";
    }
    return x > 0.0 ? "Inf" : "-Inf";
}

const char *fmugen_x_name(int i)
{
    if (i >= 0 && i < NX) {
        return FMUGEN_REALS[FMUGEN_SLOT_Q + i].name;
    }
    return "?";
}

void fmugen_set_start_values(fmugen_instance *inst)
{
    int i;
    for (i = 0; i < FMUGEN_NREAL; i++) {
        inst->r[i] = FMUGEN_REALS[i].start;
    }
    inst->integrator = FMUGEN_DEFAULT_INTEGRATOR;
    inst->time = 0.0;
    inst->stop_defined = 0;
    inst->stop_time = 0.0;
    inst->h_carry = 0.0;
    fmugen_prepare_parameters(inst);
}

void fmugen_prepare_parameters(fmugen_instance *inst)
{
    /* cannot fail: both pointers are the instance's own */
    (void)FMUGEN_PREPARE(&inst->r[FMUGEN_SLOT_P], &inst->prepared);
    inst->parameters_generation++; /* what was computed with the old parameters is stale */
}

int fmugen_integrator_known(long long value)
{
    int k;
    for (k = 0; k < FMUGEN_N_INTEGRATORS; k++) {
        if ((long long)FMUGEN_INTEGRATORS[k].value == value) {
            return 1;
        }
    }
    return 0;
}

const char *fmugen_integrator_name(int value)
{
    int k;
    for (k = 0; k < FMUGEN_N_INTEGRATORS; k++) {
        if (FMUGEN_INTEGRATORS[k].value == value) {
            return FMUGEN_INTEGRATORS[k].name;
        }
    }
    return NULL;
}

void fmugen_log_dynamics_failure(const fmugen_instance *inst, int code, double t)
{
    if (code == FMUGEN_ERR_NOT_PD) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "mass matrix is not positive definite at t=%.9g", t);
    } else if (code == FMUGEN_ERR_NULL) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "forward dynamics failed (NULL pointer, internal error) at t=%.9g", t);
    } else {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "forward dynamics failed with code %d at t=%.9g", code, t);
    }
}

/* T, U, E of x = [q, qd] with the current p; nothing is written on failure. */
fmugen_status fmugen_outputs_at(const fmugen_instance *inst, const double x[], double t,
                                double out[3])
{
    double T = 0.0, U = 0.0, E;
    int rc = FMUGEN_ENERGY(&inst->prepared, x, x + NQ, &T, &U);
    if (rc != FMUGEN_OK) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "energy computation failed with code %d at t=%.9g", rc, t);
        return FMUGEN_STATUS_ERROR;
    }
    E = T + U;
    if (!isfinite(T) || !isfinite(U) || !isfinite(E)) {
        const char *name = !isfinite(T) ? "T" : (!isfinite(U) ? "U" : "E");
        double bad = !isfinite(T) ? T : (!isfinite(U) ? U : E);
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "%s is %s at t=%.9g", name,
                         fmugen_nonfinite_word(bad), t);
        return FMUGEN_STATUS_ERROR;
    }
    out[0] = T;
    out[1] = U;
    out[2] = E;
    return FMUGEN_STATUS_OK;
}

#ifdef FMUGEN_NCONTACTS
/* Each contact point's force (world frame) and penetration into its 4 slots (unchanged on failure). */
static fmugen_status contact_outputs(fmugen_instance *inst)
{
    double f[3 * FMUGEN_NCONTACTS], depth[FMUGEN_NCONTACTS];
    const double *q = &inst->r[FMUGEN_SLOT_Q];
    int j, k, rc = FMUGEN_CONTACT_FORCES(&inst->prepared, q, &inst->r[FMUGEN_SLOT_QD], f);
    if (rc == FMUGEN_OK) {
        rc = FMUGEN_CONTACT_PENETRATION(&inst->prepared, q, depth);
    }
    if (rc != FMUGEN_OK) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "contact forces failed with code %d at t=%.9g",
                         rc, inst->time);
        return FMUGEN_STATUS_ERROR;
    }
    for (k = 0; k < FMUGEN_NCONTACTS; k++) {
        for (j = 0; j < 3; j++) {
            inst->r[FMUGEN_SLOT_CONTACT + 4 * k + j] = f[3 * k + j];
        }
        inst->r[FMUGEN_SLOT_CONTACT + 4 * k + 3] = depth[k];
    }
    return FMUGEN_STATUS_OK;
}
#endif

/* T, U, E (and a floating base's and the contact points' outputs) from the current q, qd, p
 * into their slots (T, U, E unchanged on failure). */
fmugen_status fmugen_compute_outputs(fmugen_instance *inst)
{
    double out[3];
    fmugen_status status = fmugen_outputs_at(inst, &inst->r[FMUGEN_SLOT_Q], inst->time, out);
    if (status <= FMUGEN_STATUS_WARNING) {
        status = fmugen_worse(status, fmugen_compute_base_outputs(inst));
    }
    if (status > FMUGEN_STATUS_WARNING) {
        return status;
    }
#ifdef FMUGEN_NCONTACTS
    status = fmugen_worse(status, contact_outputs(inst));
    if (status > FMUGEN_STATUS_WARNING) {
        return status;
    }
#endif
    inst->r[FMUGEN_SLOT_KINETIC] = out[0];
    inst->r[FMUGEN_SLOT_POTENTIAL] = out[1];
    inst->r[FMUGEN_SLOT_ENERGY] = out[2];
    return status;
}

#ifdef FMUGEN_NV
static double quaternion_norm2(const double *x)
{
    const double *quat = x + FMUGEN_QUATERNION;
    return quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3];
}
#endif

/* dq/dt of x = [q, qd] into qdot[NQ]: qd on a fixed base; a floating base's from the generated
 * quaternion kinematics with the stabilising term (FMUGEN_QUATERNION_GAIN, fmugen_core.h). */
static int configuration_rate(const fmugen_instance *inst, const double *x, double *qdot)
{
#ifdef FMUGEN_NV
    double drift = FMUGEN_QUATERNION_GAIN * (1.0 - quaternion_norm2(x));
    int k, rc = FMUGEN_CONFIGURATION_RATE(&inst->prepared, x, x + NQ, qdot);
    for (k = 0; k < 4; k++) {
        qdot[FMUGEN_QUATERNION + k] += drift * x[FMUGEN_QUATERNION + k];
    }
    return rc;
#else
    (void)inst;
    memcpy(qdot, x + NQ, NQ * sizeof(double));
    return FMUGEN_OK;
#endif
}

int fmugen_normalise_configuration(double *x)
{
#ifdef FMUGEN_NV
    double norm = sqrt(quaternion_norm2(x));
    int k;
    if (!(norm > 0.0) || !isfinite(norm)) {
        return 0;
    }
    for (k = 0; k < 4; k++) {
        x[FMUGEN_QUATERNION + k] /= norm;
    }
#else
    (void)x;
#endif
    return 1;
}

/* qdd of x = [q, qd] with the instance's inputs and parameters: the generated forward dynamics,
 * or with the joint stops and effort clips (fmugen_stops.c) where the model has them. */
static int dynamics(const fmugen_instance *inst, const double *x, double *qdd)
{
#if FMUGEN_HAS_LIMITS
    return fmugen_stop_dynamics(inst, x, qdd, NULL);
#else
    return FMUGEN_FORWARD_DYNAMICS(&inst->prepared, x, x + NQ, &inst->r[FMUGEN_SLOT_INPUT], qdd);
#endif
}

/* dx = [dq/dt, forward_dynamics(p, q, qd, u)] at the current state and inputs;
 * dx must not alias the state. */
fmugen_status fmugen_compute_derivatives(const fmugen_instance *inst, double *dx)
{
    int i, rc;

    rc = configuration_rate(inst, &inst->r[FMUGEN_SLOT_Q], dx);
    if (rc == FMUGEN_OK) {
        rc = dynamics(inst, &inst->r[FMUGEN_SLOT_Q], dx + NQ);
    }
    if (rc != FMUGEN_OK) {
        fmugen_log_dynamics_failure(inst, rc, inst->time);
        return FMUGEN_STATUS_ERROR;
    }
    for (i = 0; i < NX; i++) {
        if (!isfinite(dx[i])) {
            fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "der(%s) is %s at t=%.9g",
                             fmugen_x_name(i), fmugen_nonfinite_word(dx[i]), inst->time);
            return FMUGEN_STATUS_ERROR;
        }
    }
    return FMUGEN_STATUS_OK;
}

/* Right-hand side for the integrators: y = [q, qd], dydt = [dq/dt, qdd]. The model is
 * autonomous (the inputs are held over a step), so t, step-local time, is unused. */
int fmugen_rhs(void *ctx, double t, const double *y, double *dydt)
{
    const fmugen_instance *inst = (const fmugen_instance *)ctx;
    int rc = configuration_rate(inst, y, dydt);
    (void)t;
    if (rc != FMUGEN_OK) {
        return rc;
    }
    return dynamics(inst, y, dydt + NQ);
}

fmugen_status fmugen_handle_events(fmugen_instance *inst, int *x_changed)
{
#if FMUGEN_N_STOPS
    double x[NX], saved[FMUGEN_NREAL];
    int changed = 0, rc;
    memcpy(saved, inst->r, sizeof saved);
    memcpy(x, &inst->r[FMUGEN_SLOT_Q], sizeof x);
    rc = fmugen_stops_update(inst, x, &changed);
    if (rc != FMUGEN_OK) {
        memcpy(inst->r, saved, sizeof saved); /* nothing changes */
        if (rc == FMUGEN_ERR_CYCLE) {
            fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                             "the joint stops' modes do not settle at t=%.9g", inst->time);
        } else {
            fmugen_log_dynamics_failure(inst, rc, inst->time);
        }
        return FMUGEN_STATUS_ERROR;
    }
    memcpy(&inst->r[FMUGEN_SLOT_Q], x, sizeof x);
    *x_changed = (changed & 1) != 0;
#else
    *x_changed = 0;
    (void)inst;
#endif
    return FMUGEN_STATUS_OK;
}

/* ---- A floating base's outputs (a fixed base has none) ---- */

#ifdef FMUGEN_NV
/* The rotation of the unit quaternion x y z w, row-major. */
static void rotation(const double *quat, double R[9])
{
    double x = quat[0], y = quat[1], z = quat[2], w = quat[3];
    R[0] = 1.0 - 2.0 * (y * y + z * z);
    R[1] = 2.0 * (x * y - z * w);
    R[2] = 2.0 * (x * z + y * w);
    R[3] = 2.0 * (x * y + z * w);
    R[4] = 1.0 - 2.0 * (x * x + z * z);
    R[5] = 2.0 * (y * z - x * w);
    R[6] = 2.0 * (x * z - y * w);
    R[7] = 2.0 * (y * z + x * w);
    R[8] = 1.0 - 2.0 * (x * x + y * y);
}

/* Roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll), as Pinocchio's rpy.matrixToRpy: roll and
 * yaw in [-pi, pi], pitch in [-pi/2, pi/2] (atan2 of the entries; the pitch from the norm of
 * the first column, well conditioned near +-pi/2). At pitch = +-pi/2 exactly only roll - yaw
 * (or roll + yaw) is defined; atan2(0, 0) = 0 then gives both as 0, where Eigen's eulerAngles
 * may split them otherwise. */
static void roll_pitch_yaw(const double R[9], double rpy[3])
{
    rpy[0] = atan2(R[7], R[8]);
    rpy[1] = atan2(-R[6], sqrt(R[0] * R[0] + R[3] * R[3]));
    rpy[2] = atan2(R[3], R[0]);
}

static void rotate(const double R[9], const double *v, double *out)
{
    int i;
    for (i = 0; i < 3; i++) {
        out[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
    }
}

/* The group of the output in slot s, within y[] (y[0] is FMUGEN_SLOT_BASE_POSITION). */
#define AT(s) (y + ((s) - FMUGEN_SLOT_BASE_POSITION))
#endif

fmugen_status fmugen_compute_base_outputs(fmugen_instance *inst)
{
#ifdef FMUGEN_NV
    double y[FMUGEN_N_BASE_OUTPUTS], R[9], q[FMUGEN_NQ];
    const double *v = &inst->r[FMUGEN_SLOT_QD];
    const double *quat = &inst->r[FMUGEN_SLOT_Q + FMUGEN_QUATERNION];
    double norm = sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3]);
    int k, rc;

    if (!(norm > 0.0) || !isfinite(norm)) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "the base's quaternion is zero or not finite at t=%.9g", inst->time);
        return FMUGEN_STATUS_ERROR;
    }
    /* every output of the configuration with the unit quaternion (model exchange's states are
     * off the unit sphere by the integrator's error) */
    memcpy(q, &inst->r[FMUGEN_SLOT_Q], sizeof q);
    for (k = 0; k < 4; k++) {
        q[FMUGEN_QUATERNION + k] = quat[k] / norm;
    }
    memcpy(AT(FMUGEN_SLOT_BASE_POSITION), q, 3 * sizeof(double));
    memcpy(AT(FMUGEN_SLOT_BASE_QUATERNION), q + FMUGEN_QUATERNION, 4 * sizeof(double));
    rotation(AT(FMUGEN_SLOT_BASE_QUATERNION), R);
    roll_pitch_yaw(R, AT(FMUGEN_SLOT_BASE_RPY));
    rotate(R, v, AT(FMUGEN_SLOT_BASE_VELOCITY));
    rotate(R, v + 3, AT(FMUGEN_SLOT_BASE_ANGULAR_VELOCITY));
    rc = FMUGEN_CENTER_OF_MASS(&inst->prepared, q, AT(FMUGEN_SLOT_COM));
    if (rc == FMUGEN_OK) {
        rc = FMUGEN_CENTROIDAL_MOMENTUM(&inst->prepared, q, v, AT(FMUGEN_SLOT_MOMENTUM));
    }
    if (rc != FMUGEN_OK) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "centre of mass or momentum failed with code %d at t=%.9g", rc, inst->time);
        return FMUGEN_STATUS_ERROR;
    }
    for (k = 0; k < FMUGEN_N_BASE_OUTPUTS; k++) {
        if (!isfinite(y[k])) {
            fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "%s is %s at t=%.9g",
                             FMUGEN_REALS[FMUGEN_SLOT_BASE_POSITION + k].name,
                             fmugen_nonfinite_word(y[k]), inst->time);
            return FMUGEN_STATUS_ERROR;
        }
    }
    memcpy(&inst->r[FMUGEN_SLOT_BASE_POSITION], y, sizeof y);
#else
    (void)inst;
#endif
    return FMUGEN_STATUS_OK;
}
