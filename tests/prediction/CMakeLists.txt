safelane_add_test(test_prediction LABEL unit
  SOURCES test_nn.cpp test_readers.cpp test_dataset.cpp test_predictors.cpp test_model_file.cpp test_neighbour_grid.cpp test_social.cpp
  DEPS safelane::prediction nlohmann_json::nlohmann_json)
target_compile_definitions(test_prediction PRIVATE SAFELANE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
if(TARGET safelane_prediction_avx2)  # the AVX2 inference module is built: on an AVX2 CPU it must load
  target_compile_definitions(test_prediction PRIVATE SAFELANE_TEST_EXPECT_SIMD_MODULE=1)
endif()

# Needs the NGSIM subset: $SAFELANE_SHARED_DATA/ngsim-us101-subset/tracks (.ci/run sets it).
safelane_add_test(test_prediction_ngsim LABEL integration
  SOURCES test_ngsim_subset.cpp
  DEPS safelane::prediction)
