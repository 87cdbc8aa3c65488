"""Built-in scenario files (``pycoop.load_scenario("seed")``)."""
