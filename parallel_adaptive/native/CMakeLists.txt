# The compiled per-step path: a C++ extension on Pinocchio's C++ API, bound with nanobind.
#
# It links against the libpinocchio_default of the installed `pin` wheel and uses
# Eigen's headers from `cmeel-eigen`; both are build requirements (pyproject.toml),
# found through the cmeel prefix of the Python that builds it. The model itself
# comes from the same pin.Model as the Python side, through Pinocchio's serialization.
cmake_minimum_required(VERSION 3.18)
project(parallel_adaptive_native LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_LOADED)
  message(FATAL_ERROR "parallel_adaptive needs a C++17 compiler to build its compiled per-step path "
                      "(for example: apt install g++, or conda install cxx-compiler)")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# the cmeel prefix of the building Python: Pinocchio's headers and library, Boost, Eigen
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import cmeel, pathlib; print(pathlib.Path(cmeel.__path__[0]).parent / 'cmeel.prefix')"
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE CMEEL_PREFIX RESULT_VARIABLE CMEEL_FOUND)
set(PINOCCHIO_LIBRARY "${CMEEL_PREFIX}/lib/libpinocchio_default.so")
if(NOT CMEEL_FOUND EQUAL 0 OR NOT EXISTS "${PINOCCHIO_LIBRARY}" OR NOT EXISTS "${CMEEL_PREFIX}/include/eigen3")
  message(FATAL_ERROR "Pinocchio's library and Eigen's headers were not found under '${CMEEL_PREFIX}': "
                      "the build needs the pin and cmeel-eigen wheels (pyproject.toml's build requirements)")
endif()

# Pinocchio's imported target, by hand: its installed CMake config also asks for
# packages (urdfdom headers) that the wheel does not ship and this extension does not use.
add_library(pinocchio_default SHARED IMPORTED)
set_target_properties(pinocchio_default PROPERTIES
  IMPORTED_LOCATION "${PINOCCHIO_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${CMEEL_PREFIX}/include;${CMEEL_PREFIX}/include/eigen3"
  INTERFACE_COMPILE_DEFINITIONS
    "PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION;BOOST_MPL_LIMIT_LIST_SIZE=30;BOOST_MPL_LIMIT_VECTOR_SIZE=30;BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS;BOOST_FUSION_INVOKE_MAX_ARITY=12"
  INTERFACE_LINK_LIBRARIES "${CMEEL_PREFIX}/lib/libboost_serialization.so")

nanobind_add_module(kernels NB_STATIC NOMINSIZE src/module.cpp src/closed_loop.cpp src/plant.cpp src/lifted.cpp
                    src/law.cpp src/run.cpp src/task_law.cpp src/model_law.cpp)
target_include_directories(kernels PRIVATE src)
target_link_libraries(kernels PRIVATE pinocchio_default)
# the libraries are those `import pinocchio` has loaded already; found by soname at import
install(TARGETS kernels LIBRARY DESTINATION parallel_adaptive/native)

# the shipped robot descriptions, as the package parallel_adaptive_robots
install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/../../robots/" DESTINATION parallel_adaptive_robots
        PATTERN "__pycache__" EXCLUDE)
