/* fmugen_base.c - a floating base's outputs: the base's position and unit
 * quaternion, its roll-pitch-yaw, its velocity and angular velocity in the
 * world frame, the centre of mass and the centroidal momentum (the generated
 * <name>_center_of_mass and <name>_centroidal_momentum), into the slots the
 * variable table gives them (fmugen/fmu/variables.py, BASE_OUTPUTS: each
 * group at FMUGEN_SLOT_<group>). A fixed base has none. Interface in
 * fmugen_core.h. */
#include <math.h>
#include <string.h>

#include "fmugen_core.h"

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
