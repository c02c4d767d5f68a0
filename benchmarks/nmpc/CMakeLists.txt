# bench_nmpc: the NMPC benchmark without the CLI (links safelane::control and the benchmark problems), for repeated
# runs and Ipopt option experiments: bench_nmpc [--only reference|default] [--runs R]
# [--steps S] [--cold-repeats C] [--warm-start default|primal|primal-dual] [--wall-limit S] [--trace] [--ipopt name=value ...]
add_executable(bench_nmpc bench_nmpc.cpp)
target_link_libraries(bench_nmpc PRIVATE safelane::control safelane_nmpc_problems)
safelane_executable_flags(bench_nmpc)
