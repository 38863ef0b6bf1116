cmake_minimum_required(VERSION 3.18)
project(wmm_accel LANGUAGES NONE)

# Without a C++ compiler, nothing is built and the install succeeds: wmm then runs its
# Python path (the same results to round-off) and says why (wmm.model.compiled).
include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  message(WARNING "wmm_accel: no C++ compiler found: the compiled kernel is not built; "
                  "wmm uses its Python path (install a C++17 compiler, e.g. g++, and reinstall "
                  "./accel to build it)")
  return()
endif()
enable_language(CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(nanobind CONFIG REQUIRED)

# Pinocchio (header-only use), Eigen and Boost from the wheels pip installed (pin and its
# cmeel dependencies, cmeel-eigen): their prefix is cmeel's, which `python -m cmeel cmake`
# prints. Only Boost.Serialization is linked (the model comes as Pinocchio's text archive).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET
  RESULT_VARIABLE CMEEL_RC)
if(NOT CMEEL_RC EQUAL 0 OR NOT EXISTS "${CMEEL_PREFIX}/include/pinocchio/multibody.hpp")
  message(FATAL_ERROR "wmm_accel: Pinocchio's headers were not found under cmeel's prefix "
                      "('${CMEEL_PREFIX}'): install the pin wheel first")
endif()
if(NOT EXISTS "${CMEEL_PREFIX}/include/eigen3/Eigen/Core")
  message(FATAL_ERROR "wmm_accel: Eigen's headers were not found under '${CMEEL_PREFIX}/include/eigen3' "
                      "(pip install cmeel-eigen)")
endif()
find_library(BOOST_SERIALIZATION NAMES boost_serialization PATHS "${CMEEL_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)

nanobind_add_module(wmm_accel NB_STATIC NOMINSIZE src/wmm_accel.cpp)
target_include_directories(wmm_accel SYSTEM PRIVATE "${CMEEL_PREFIX}/include" "${CMEEL_PREFIX}/include/eigen3")
target_compile_definitions(wmm_accel PRIVATE
  BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30 BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  BOOST_FUSION_INVOKE_MAX_ARITY=12)
target_link_libraries(wmm_accel PRIVATE "${BOOST_SERIALIZATION}")
# No fused multiply-adds: the operations round as Python's and numpy's do.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(wmm_accel PRIVATE -ffp-contract=off)
endif()
# At run time the library is where pip put it: cmeel.prefix/lib beside the extension.
set_target_properties(wmm_accel PROPERTIES INSTALL_RPATH "$ORIGIN/cmeel.prefix/lib"
                                           BUILD_WITH_INSTALL_RPATH ON)
install(TARGETS wmm_accel LIBRARY DESTINATION .)
