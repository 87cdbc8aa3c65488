/* Written by pycoop generate; do not edit. */
const char *pycoop_model_hash(void) { return "5751db6b0e68615d8f2224891d0e69254f5474cbf6fc18da026842374abd51bd"; }
