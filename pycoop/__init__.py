"""pycoop: closed-chain dynamics and hybrid force/motion control of two arms carrying an object."""
