/*
 * Example firmware loop: a fixed-step steer controller for the benchmark bicycle.
 *
 * The generated model (bike.h / bike.c, emitted with `mmsgen generate --real float --prefix bike`)
 * is used twice: as the plant standing in for the real bicycle (sensor_read and actuator_write are
 * the stubs a firmware replaces with its drivers), and by nothing else: the controller itself is the
 * linear state feedback of gains.h, designed from the model's linearisation by design.py.
 *
 * No heap, no globals: all state lives in the structs on main's stack. Build: see Makefile.
 */
#include "bike.h"
#include "gains.h"

#ifdef HOST
#include <stdio.h>
#endif

#define CONTROL_DT 0.01f      /* controller period: 100 Hz */
#define PLANT_SUBSTEPS 5      /* the stand-in plant is integrated at 2 ms */
#define DURATION 10.0f

typedef struct {
    bike_real x[BIKE_NX];     /* the plant's state */
    bike_real p[BIKE_NP];     /* its parameters */
    bike_real pw[BIKE_NPW];   /* and their workspace (bike_prepare) */
    bike_real u[BIKE_NIN];    /* torques currently applied */
} plant_t;

typedef struct {
    bike_real roll, steer_r1, roll_rate, steer_rate;
} measurement_t;

/* Stub: a real firmware reads its IMU and steer encoder here. */
static int sensor_read(const plant_t *plant, measurement_t *m)
{
    bike_real y[BIKE_NY];
    int st = bike_outputs(plant->x, plant->pw, y);
    if (st != BIKE_OK) return st;
    m->roll = y[BIKE_Y_ROLL];
    m->steer_r1 = plant->x[BIKE_X_R1];
    m->roll_rate = plant->x[BIKE_X_OMEGA0Y];
    m->steer_rate = plant->x[BIKE_X_R1DOT];
    return BIKE_OK;
}

/* Stub: a real firmware writes the steer motor's torque command here. */
static void actuator_write(plant_t *plant, bike_real steer_torque)
{
    plant->u[BIKE_U_TAU_R1] = steer_torque;
}

static bike_real steer_controller(const measurement_t *m)
{
#ifdef OPEN_LOOP
    (void)m;
    return 0.0f;
#else
    return -(K_ROLL * m->roll + K_STEER * m->steer_r1 + K_ROLL_RATE * m->roll_rate + K_STEER_RATE * m->steer_rate);
#endif
}

int main(void)
{
    plant_t plant = {{0}, {0}, {0}, {0}};
    measurement_t m;
    bike_real init[BIKE_NINIT];
    bike_real worst_late_roll = 0.0f;
    int k, j, steps = (int)(DURATION / CONTROL_DT + 0.5f), st;

    bike_default_parameters(plant.p);
    if ((st = bike_prepare(plant.p, plant.pw)) != BIKE_OK) return 10 + st;
    bike_initial_defaults(init);                   /* upright at the origin, heading forward, at rest */
    init[BIKE_INIT_V0Y] = DESIGN_SPEED;
    init[BIKE_INIT_OMEGA0Y] = 0.3f;                /* a push sideways */
    if ((st = bike_initial_state(init, plant.pw, plant.x)) != BIKE_OK) return 10 + st;   /* on the ground */

    for (k = 0; k < steps; ++k) {
        if ((st = sensor_read(&plant, &m)) != BIKE_OK) return 10 + st;
        actuator_write(&plant, steer_controller(&m));
        for (j = 0; j < PLANT_SUBSTEPS; ++j) {
            st = bike_rk4_step(plant.x, plant.u, plant.pw, CONTROL_DT / PLANT_SUBSTEPS, plant.x);
            if (st != BIKE_OK) {
#ifdef HOST
                printf("plant stopped at t = %.2f s with status %d (roll %.3f rad)\n",
                       (double)(k * CONTROL_DT), st, (double)m.roll);
#endif
                return 10 + st;
            }
        }
        if (k * CONTROL_DT >= DURATION - 1.0f) {
            bike_real r = m.roll < 0 ? -m.roll : m.roll;
            if (r > worst_late_roll) worst_late_roll = r;
        }
        if (m.roll > 1.2f || m.roll < -1.2f) {
#ifdef HOST
            printf("fell over at t = %.2f s\n", (double)(k * CONTROL_DT));
#endif
            return 3;
        }
    }
#ifdef HOST
    printf("t = %.1f s: roll %.2e rad, steer %.2e rad, V0y %.4f m/s; max |roll| over the last second %.2e rad\n",
           (double)DURATION, (double)m.roll, (double)m.steer_r1, (double)plant.x[BIKE_X_V0Y], (double)worst_late_roll);
#endif
    return worst_late_roll < 0.01f ? 0 : 1;
}
