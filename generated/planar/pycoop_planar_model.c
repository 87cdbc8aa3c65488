/* Written by pycoop generate; do not edit. The model table of pycoop_model.h. */
#include "pycoop_model.h"
#include "pycoop_planar_kernels.h"

static const char *const KIN_NAMES[] = {
    "gravity_x",
    "gravity_y",
    "a.base_x",
    "a.base_y",
    "a.base_theta",
    "a.grasp_x",
    "a.grasp_y",
    "a.grasp_cos",
    "a.grasp_sin",
    "a.elbow",
    "a.length1",
    "a.length2",
    "a.length3",
    "b.base_x",
    "b.base_y",
    "b.base_theta",
    "b.grasp_x",
    "b.grasp_y",
    "b.grasp_cos",
    "b.grasp_sin",
    "b.elbow",
    "b.length1",
    "b.length2",
    "b.length3"
};
static const char *const THETA_NAMES[] = {
    "a.link1.m",
    "a.link1.mc",
    "a.link1.I",
    "a.link2.m",
    "a.link2.mc",
    "a.link2.I",
    "a.link3.m",
    "a.link3.mc",
    "a.link3.I",
    "b.link1.m",
    "b.link1.mc",
    "b.link1.I",
    "b.link2.m",
    "b.link2.mc",
    "b.link2.I",
    "b.link3.m",
    "b.link3.mc",
    "b.link3.I",
    "object.m",
    "object.I"
};
static const int ARM_JOINTS[] = {3, 3};
static const int COORDINATE_JOINT[] = {0, 1, 2, 3, 4, 5};

static const pycoop_model MODEL = {
    PYCOOP_MODEL_ABI_VERSION, "planar", "pycoop_planar_",
    "ac4ae8c44df91f4cddef830b9838af7f6a4658a827e395414ef60bfbe06f15ff",
    "3.8.2",
    3, 3, 6, 2, ARM_JOINTS, COORDINATE_JOINT, 3, 3,
    3, 24, 20, 3, 2, 1e-06, 0, 63, 0,
    KIN_NAMES, THETA_NAMES,
    {
        {"pycoop_planar_closure", pycoop_planar_closure, 3, 5, pycoop_planar_closure_SZ_ARG, pycoop_planar_closure_SZ_RES, pycoop_planar_closure_SZ_IW, pycoop_planar_closure_SZ_W},
        {"pycoop_planar_terms", pycoop_planar_terms, 5, 10, pycoop_planar_terms_SZ_ARG, pycoop_planar_terms_SZ_RES, pycoop_planar_terms_SZ_IW, pycoop_planar_terms_SZ_W},
        {"pycoop_planar_regressor", pycoop_planar_regressor, 6, 1, pycoop_planar_regressor_SZ_ARG, pycoop_planar_regressor_SZ_RES, pycoop_planar_regressor_SZ_IW, pycoop_planar_regressor_SZ_W},
        {"pycoop_planar_forward_dynamics", pycoop_planar_forward_dynamics, 8, 9, pycoop_planar_forward_dynamics_SZ_ARG, pycoop_planar_forward_dynamics_SZ_RES, pycoop_planar_forward_dynamics_SZ_IW, pycoop_planar_forward_dynamics_SZ_W},
        {"pycoop_planar_control_terms", pycoop_planar_control_terms, 8, 7, pycoop_planar_control_terms_SZ_ARG, pycoop_planar_control_terms_SZ_RES, pycoop_planar_control_terms_SZ_IW, pycoop_planar_control_terms_SZ_W},
        {"pycoop_planar_object_state", pycoop_planar_object_state, 3, 2, pycoop_planar_object_state_SZ_ARG, pycoop_planar_object_state_SZ_RES, pycoop_planar_object_state_SZ_IW, pycoop_planar_object_state_SZ_W},
        {"pycoop_planar_energy", pycoop_planar_energy, 5, 2, pycoop_planar_energy_SZ_ARG, pycoop_planar_energy_SZ_RES, pycoop_planar_energy_SZ_IW, pycoop_planar_energy_SZ_W},
        {"pycoop_planar_desired", pycoop_planar_desired, 5, 6, pycoop_planar_desired_SZ_ARG, pycoop_planar_desired_SZ_RES, pycoop_planar_desired_SZ_IW, pycoop_planar_desired_SZ_W},
        {"pycoop_planar_plant_rhs", pycoop_planar_plant_rhs, 8, 1, pycoop_planar_plant_rhs_SZ_ARG, pycoop_planar_plant_rhs_SZ_RES, pycoop_planar_plant_rhs_SZ_IW, pycoop_planar_plant_rhs_SZ_W},
        {0, 0, 0, 0, 0, 0, 0, 0},
        {0, 0, 0, 0, 0, 0, 0, 0}
    },
    0
};

PYCOOP_EXPORT const pycoop_model *pycoop_planar_model(void) { return &MODEL; }
