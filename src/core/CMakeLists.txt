set(commit_file ${CMAKE_CURRENT_BINARY_DIR}/git_commit.cpp)
add_custom_target(safelane_git_commit
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${commit_file} -P ${PROJECT_SOURCE_DIR}/cmake/WriteCommit.cmake
  BYPRODUCTS ${commit_file}
  COMMENT "Recording the git commit"
  VERBATIM)

safelane_add_module(core
  SOURCES validate.cpp geometry.cpp highway.cpp trajectory.cpp version.cpp provenance.cpp io.cpp statistics.cpp checksum.cpp ${commit_file}
  DEPS Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::LIBCRYPTO)
add_dependencies(safelane_core safelane_git_commit)
target_compile_definitions(safelane_core PRIVATE
  SAFELANE_VERSION_STRING="${PROJECT_VERSION}"
  SAFELANE_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  SAFELANE_IPOPT_VERSION="${IPOPT_VERSION}"
  SAFELANE_SUNDIALS_VERSION="${SUNDIALS_VERSION}"
  SAFELANE_NLOPT_VERSION="${NLopt_VERSION}")
