# The solver comparison behind the fast path's choice of DAQP (not part of `make ext`):
#   cmake -S benchmarks/qp_solvers -B build/qp_solvers -DDAQP_SOURCE_DIR=build/daqp-0.11.0/csrc \
#     -DEIQUADPROG_PREFIX=<pip install --target DIR eiquadprog==1.3.2>/cmeel.prefix \
#     -DCMEEL_PREFIX=.venv/lib/python3.11/site-packages/cmeel.prefix
#   cmake --build build/qp_solvers && python benchmarks/qp_solvers/dump_problems.py /tmp/qps
#   build/qp_solvers/solvers /tmp/qps
cmake_minimum_required(VERSION 3.18)
project(qp_solvers LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
file(GLOB DAQP_SOURCES "${DAQP_SOURCE_DIR}/src/*.c")
add_library(daqp_static STATIC ${DAQP_SOURCES})
target_include_directories(daqp_static PUBLIC "${DAQP_SOURCE_DIR}/include")
target_compile_options(daqp_static PRIVATE -O3 -fassociative-math -fno-signed-zeros
                                           -fno-trapping-math)
add_executable(solvers solvers.cpp ../../csrc/daqp_dense.cpp)
target_include_directories(solvers PRIVATE ../../csrc "${CMEEL_PREFIX}/include"
                                           "${CMEEL_PREFIX}/include/eigen3"
                                           "${EIQUADPROG_PREFIX}/include")
target_link_libraries(solvers PRIVATE daqp_static "${EIQUADPROG_PREFIX}/lib/libeiquadprog.so")
set_target_properties(solvers PROPERTIES BUILD_RPATH "${EIQUADPROG_PREFIX}/lib")
