/* Written by pycoop generate; do not edit. */
const char *pycoop_model_hash(void) { return "b0f8bc0028228529086f7edea78caeed6ddc75cbc8bb29e0afff5556711e02f1"; }
