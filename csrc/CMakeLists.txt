# The compiled fast path (ambit_lab/control/fast/_fastqp): nanobind + pinocchio (from the pin
# wheel's cmeel prefix) + DAQP's C sources (from the daqp sdist, see DAQP_SOURCE_DIR).
cmake_minimum_required(VERSION 3.18)
project(ambit_fastqp LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import cmeel; print(cmeel.__path__[0] + '.prefix')"
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE CMEEL_PREFIX)
list(APPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")
find_package(nanobind CONFIG REQUIRED)

# pinocchio as the pin wheel ships it: headers and libpinocchio_default (the explicit template
# instantiations that the Python bindings use too) + boost serialization, with the compile
# definitions of its exported target (pinocchioTargets.cmake); its CMake config itself needs
# urdfdom_headers, which no wheel ships.
find_library(PINOCCHIO_DEFAULT_LIB pinocchio_default PATHS "${CMEEL_PREFIX}/lib" NO_DEFAULT_PATH
             REQUIRED)
find_library(BOOST_SERIALIZATION_LIB boost_serialization PATHS "${CMEEL_PREFIX}/lib"
             NO_DEFAULT_PATH REQUIRED)
find_path(EIGEN_INCLUDE_DIR Eigen/Core PATHS "${CMEEL_PREFIX}/include/eigen3" NO_DEFAULT_PATH
          REQUIRED)
add_library(pinocchio_wheel INTERFACE)
target_include_directories(pinocchio_wheel SYSTEM INTERFACE "${CMEEL_PREFIX}/include"
                                                            "${EIGEN_INCLUDE_DIR}")
target_compile_definitions(pinocchio_wheel INTERFACE
  PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION PINOCCHIO_WITH_HPP_FCL COAL_DISABLE_HPP_FCL_WARNINGS
  BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30)
target_link_libraries(pinocchio_wheel INTERFACE "${PINOCCHIO_DEFAULT_LIB}"
                                                "${BOOST_SERIALIZATION_LIB}")

if(NOT DAQP_SOURCE_DIR)
  message(FATAL_ERROR "set DAQP_SOURCE_DIR to the csrc folder of the daqp 0.11.0 sdist")
endif()
file(GLOB DAQP_SOURCES "${DAQP_SOURCE_DIR}/src/*.c")
add_library(daqp_static STATIC ${DAQP_SOURCES})
target_include_directories(daqp_static PUBLIC "${DAQP_SOURCE_DIR}/include")
# the flags of the daqp Python package's own build (setup.py), for the same arithmetic
target_compile_options(daqp_static PRIVATE -O3 -fassociative-math -fno-signed-zeros
                                           -fno-trapping-math)

nanobind_add_module(_fastqp NB_STATIC NOMINSIZE module.cpp wbik.cpp torque_qp.cpp measure.cpp
                    daqp_dense.cpp)
target_link_libraries(_fastqp PRIVATE pinocchio_wheel daqp_static)
set_target_properties(_fastqp PROPERTIES
  BUILD_RPATH "${CMEEL_PREFIX}/lib"
  INSTALL_RPATH "${CMEEL_PREFIX}/lib"
  LIBRARY_OUTPUT_DIRECTORY "${AMBIT_OUTPUT_DIR}")
