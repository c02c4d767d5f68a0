# Prediction benchmarks: programs that print figures (no timed tests).
add_executable(bench_ngsim_throughput bench_ngsim_throughput.cpp)
target_link_libraries(bench_ngsim_throughput PRIVATE safelane::prediction nlohmann_json::nlohmann_json)
safelane_executable_flags(bench_ngsim_throughput)

add_executable(bench_lstm_vs_torch bench_lstm_vs_torch.cpp)
target_link_libraries(bench_lstm_vs_torch PRIVATE safelane::prediction nlohmann_json::nlohmann_json)
target_compile_definitions(bench_lstm_vs_torch PRIVATE SAFELANE_TORCH_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/torch_lstm.py")
safelane_executable_flags(bench_lstm_vs_torch)

# One model file on the windows of an NGSIM split: network and interface windows per second
# (examples/python/torch_lstm.py times PyTorch on the same batches).
add_executable(bench_model_windows bench_model_windows.cpp)
target_link_libraries(bench_model_windows PRIVATE safelane::prediction nlohmann_json::nlohmann_json)
safelane_executable_flags(bench_model_windows)
