/* Written by pycoop generate; do not edit. Dimensions of the model pycoop_planar_. */
#ifndef PYCOOP_PLANAR_DIMS_H
#define PYCOOP_PLANAR_DIMS_H

#define PYCOOP_PLANAR_N_JOINTS 3 /* joints per arm */
#define PYCOOP_PLANAR_N_TASK 3 /* wrench / task dimension */
#define PYCOOP_PLANAR_N_POSE 3 /* object pose coordinates */
#define PYCOOP_PLANAR_N_KIN 24 /* kinematic parameters */
#define PYCOOP_PLANAR_N_THETA 20 /* inertial parameters */

#endif /* PYCOOP_PLANAR_DIMS_H */
