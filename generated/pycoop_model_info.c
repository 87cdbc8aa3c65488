/* Written by pycoop generate; do not edit. */
const char *pycoop_model_hash(void) { return "56bff5cb9c29c6c711da23a923e72ec25475c47c6e8367df120dc370bc1da1f9"; }
