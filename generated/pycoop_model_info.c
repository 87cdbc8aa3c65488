/* Written by pycoop generate; do not edit. */
const char *pycoop_model_hash(void) { return "03be64bc8debaffe96ea2b7116f547015876763dc2381572cdccedc2f1cf0f6d"; }
