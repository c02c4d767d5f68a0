# project/ is a separate CMake project that uses the *installed* safelane (find_package). It is
# not part of this build: the test install_consumer (tests/CMakeLists.txt) installs safelane into
# the build tree and builds and runs project/ against it. See project/CMakeLists.txt.
