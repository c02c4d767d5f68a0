file(GLOB prediction_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
safelane_add_module(prediction
  SOURCES ${prediction_sources}
  DEPS safelane::core Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# Last fallback of the model lookup (safelane/prediction/model.hpp): the source tree's models/.
target_compile_definitions(safelane_prediction PRIVATE SAFELANE_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# The AVX2/FMA build of the LSTM inference (simd/, loaded at run time by simd_dispatch.cpp on a
# CPU that has it). Hidden visibility keeps its Eigen instantiations inside the module. Not
# needed when the whole build already targets the build machine (SAFELANE_NATIVE).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag("-mavx2 -mfma" SAFELANE_HAVE_AVX2_FLAGS)
if(SAFELANE_HAVE_AVX2_FLAGS AND NOT SAFELANE_NATIVE AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_library(safelane_prediction_avx2 MODULE simd/lstm_infer_avx2.cpp)
  target_include_directories(safelane_prediction_avx2 PRIVATE ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(safelane_prediction_avx2 PRIVATE Eigen3::Eigen safelane_warnings safelane_build_flags)
  target_compile_options(safelane_prediction_avx2 PRIVATE -mavx2 -mfma)
  set_target_properties(safelane_prediction_avx2 PROPERTIES
    PREFIX "lib" OUTPUT_NAME safelane_prediction_avx2
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/safelane)
  add_dependencies(safelane_prediction safelane_prediction_avx2)
  target_compile_definitions(safelane_prediction PRIVATE
    SAFELANE_SIMD_MODULE="libsafelane_prediction_avx2.so"
    SAFELANE_SIMD_BUILD_DIR="${PROJECT_BINARY_DIR}/lib/safelane"
    SAFELANE_SIMD_INSTALL_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/safelane")
  install(TARGETS safelane_prediction_avx2 LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/safelane)
endif()
target_link_libraries(safelane_prediction PRIVATE ${CMAKE_DL_LIBS})
