/* Written by pycoop generate; do not edit. */
const char *pycoop_model_hash(void) { return "e2b0c7bb137341edf134f43c58bb2664ab3be65c645b265b3c7297cbf143385d"; }
