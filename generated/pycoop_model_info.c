/* Written by pycoop generate; do not edit. */
const char *pycoop_model_hash(void) { return "ec75d062c996142d303d4b250ad138335469660849535e46e26863c54e71b342"; }
