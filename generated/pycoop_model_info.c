/* Written by pycoop generate; do not edit. */
const char *pycoop_model_hash(void) { return "96e17c4f0c26e3a85d12eac56b6f46c5a6b77ef6e3de04ff1b9ad8b9d99f9be9"; }
