# Every dependency comes from a Debian 12 package; scripts/install-deps.sh installs them.
find_package(PkgConfig REQUIRED)
# Ipopt ships no CMake config; its pkg-config flags carry -DHAVE_CSTDDEF, which IpSmartPtr.hpp needs.
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET GLOBAL ipopt>=3.11)
# SHA-256 of model files (core/checksum.hpp): OpenSSL's libcrypto (libssl-dev, which Debian 12's
# libsundials-dev already pulls in through PETSc).
pkg_check_modules(LIBCRYPTO REQUIRED IMPORTED_TARGET GLOBAL libcrypto>=3.0)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED CONFIG COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
# Debian ships two NLopt configs; only the nlopt_cxx one has the C++ API (and all algorithms).
if(NOT NLopt_DIR AND EXISTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx)
  set(NLopt_DIR /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx)
endif()
find_package(NLopt 2.7 REQUIRED CONFIG)
if(TARGET NLopt::nlopt_cxx)
  set(SAFELANE_NLOPT_TARGET NLopt::nlopt_cxx)
else()
  set(SAFELANE_NLOPT_TARGET NLopt::nlopt)
endif()
find_package(nlohmann_json 3.10 REQUIRED CONFIG)
find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(Threads REQUIRED)

# MPI mode of `benchmark closed-loop` (docs/scaling.md): Debian's OpenMPI (libopenmpi-dev,
# openmpi-bin). ON by default when an MPI is found; OFF builds the same CLI without it. The
# CXX component (the project has no C language) with the C API only: no MPI C++ bindings.
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI QUIET COMPONENTS CXX)
option(SAFELANE_WITH_MPI "Build the MPI mode of benchmark closed-loop (needs libopenmpi-dev)" ${MPI_CXX_FOUND})
if(SAFELANE_WITH_MPI AND NOT MPI_CXX_FOUND)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()
