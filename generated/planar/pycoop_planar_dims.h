/* Written by pycoop generate; do not edit. Dimensions of the model pycoop_planar_. */
#ifndef PYCOOP_PLANAR_DIMS_H
#define PYCOOP_PLANAR_DIMS_H

#define PYCOOP_PLANAR_N_COORDINATES 3 /* independent coordinates */
#define PYCOOP_PLANAR_N_CARRIED 3 /* carried coordinates */
#define PYCOOP_PLANAR_N_JOINTS 6 /* joints of all arms */
#define PYCOOP_PLANAR_N_ARMS 2 /* arms */
#define PYCOOP_PLANAR_N_FORCE 3 /* internal-wrench channels */
#define PYCOOP_PLANAR_N_TASK 3 /* object motion / wrench dimension */
#define PYCOOP_PLANAR_N_POSE 3 /* object pose coordinates */
#define PYCOOP_PLANAR_N_KIN 24 /* kinematic parameters */
#define PYCOOP_PLANAR_N_THETA 20 /* inertial parameters */

#endif /* PYCOOP_PLANAR_DIMS_H */
