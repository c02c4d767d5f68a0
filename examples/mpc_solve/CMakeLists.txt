safelane_add_example(mpc_solve SOURCES mpc_solve.cpp DEPS safelane::control safelane_nmpc_problems)
