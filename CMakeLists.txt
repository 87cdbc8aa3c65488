cmake_minimum_required(VERSION 3.18)
project(pycoop VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# -Wvla: no array on the stack is sized at run time (the runtime's bounds are the header's maxima)
set(PYCOOP_STRICT -Wall -Wextra -pedantic -Werror -Wvla)
# Code generation, not semantics: libm's errno is never read, so sqrt inlines and pure libm calls
# merge; the generated kernels' helpers (casadi_sq, casadi_fabs) are not static, and in a shared
# library only -fno-semantic-interposition lets the compiler inline them.
set(PYCOOP_CODEGEN -fno-math-errno -fno-semantic-interposition)

# The hand-written runtime (cbuild/): controller, plant, simulation loop; generic in the
# dimensions, it reaches a model's kernels through the model's table (pycoop_model.h).
file(GLOB PYCOOP_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cbuild/src/*.c)
add_library(pycoop SHARED ${PYCOOP_RUNTIME_SOURCES})
add_library(pycoop::pycoop ALIAS pycoop)
target_include_directories(pycoop PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cbuild/include>
  $<INSTALL_INTERFACE:include/pycoop>)
target_compile_options(pycoop PRIVATE ${PYCOOP_STRICT} ${PYCOOP_CODEGEN})
target_link_libraries(pycoop PRIVATE m)
# only the functions pycoop.h marks PYCOOP_API are exported; the runtime's internal functions are not
set_target_properties(pycoop PROPERTIES C_VISIBILITY_PRESET hidden)

# The timing loops of `pycoop bench` (cbuild/bench): a library of their own, linked to the runtime
# and installed beside it, loaded only by the benchmarks (pycoop.benchmarks._native); the runtime
# carries no benchmark code.
add_library(pycoop_bench SHARED ${CMAKE_CURRENT_SOURCE_DIR}/cbuild/bench/bench.c)
target_compile_options(pycoop_bench PRIVATE ${PYCOOP_STRICT})
target_link_libraries(pycoop_bench PRIVATE pycoop)
if(APPLE)
  set_target_properties(pycoop_bench PROPERTIES INSTALL_RPATH "@loader_path")
else()
  set_target_properties(pycoop_bench PROPERTIES INSTALL_RPATH "$ORIGIN")
endif()

# The built-in planar model (generated/planar, written by `pycoop generate` only): its kernels
# and its table, one library with the prefix pycoop_planar_. Models generated at user time are
# compiled the same way by pycoop.build (pycoop generate SCENARIO).
set(PYCOOP_PLANAR_DIR ${CMAKE_CURRENT_SOURCE_DIR}/generated/planar)
add_library(pycoop_planar SHARED ${PYCOOP_PLANAR_DIR}/pycoop_planar_kernels.c ${PYCOOP_PLANAR_DIR}/pycoop_planar_model.c)
add_library(pycoop::pycoop_planar ALIAS pycoop_planar)
target_include_directories(pycoop_planar PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cbuild/include>
  $<BUILD_INTERFACE:${PYCOOP_PLANAR_DIR}>
  $<INSTALL_INTERFACE:include/pycoop>)
target_compile_options(pycoop_planar PRIVATE ${PYCOOP_STRICT} ${PYCOOP_CODEGEN})
target_link_libraries(pycoop_planar PRIVATE m)
if(NOT SKBUILD)
  # versioned libraries for system installs; the Python wheel carries plain .so files
  set_target_properties(pycoop pycoop_planar PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
endif()
set(PYCOOP_HEADERS cbuild/include/pycoop.h cbuild/include/pycoop_model.h
  ${PYCOOP_PLANAR_DIR}/pycoop_planar_kernels.h ${PYCOOP_PLANAR_DIR}/pycoop_planar_dims.h)

if(SKBUILD)
  # Inside the Python wheel: the library and its manifest live in the pycoop package.
  # Inside the Python wheel: the runtime in pycoop/, each built-in model library beside its
  # manifest in pycoop/models/<name>/, the headers in pycoop/include, and the symbolic sources
  # under the project's namespace as pycoop/symbolic (imported only by `pycoop generate`).
  install(TARGETS pycoop pycoop_bench LIBRARY DESTINATION pycoop RUNTIME DESTINATION pycoop)
  install(TARGETS pycoop_planar LIBRARY DESTINATION pycoop/models/planar RUNTIME DESTINATION pycoop/models/planar)
  install(FILES ${PYCOOP_PLANAR_DIR}/manifest.json DESTINATION pycoop/models/planar)
  install(FILES ${PYCOOP_HEADERS} DESTINATION pycoop/include)
  install(DIRECTORY symbolic/ DESTINATION pycoop/symbolic FILES_MATCHING PATTERN "*.py"
    PATTERN "__pycache__" EXCLUDE)
else()
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS pycoop pycoop_planar EXPORT pycoopTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES ${PYCOOP_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pycoop)
  install(EXPORT pycoopTargets NAMESPACE pycoop:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pycoop)
  configure_package_config_file(cbuild/cmake/pycoopConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/pycoopConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pycoop)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pycoopConfigVersion.cmake
    COMPATIBILITY SameMajorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pycoopConfig.cmake
    ${CMAKE_CURRENT_BINARY_DIR}/pycoopConfigVersion.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pycoop)
endif()
# The CPython binding of the kernels (cbuild/python): built into the wheel, where
# pycoop/_library.py uses it in place of ctypes when it imports. It calls kernels through a
# model table's function pointers and links neither the runtime nor a model library, so the C
# libraries above stay usable without Python. Outside the wheel: -DPYCOOP_PYTHON_BINDING=ON.
option(PYCOOP_PYTHON_BINDING "Build the CPython binding pycoop._binding (always in the wheel)" OFF)
if(SKBUILD OR PYCOOP_PYTHON_BINDING)
  find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
  python_add_library(pycoop_binding MODULE WITH_SOABI cbuild/python/pycoop_binding.c)
  set_target_properties(pycoop_binding PROPERTIES OUTPUT_NAME _binding)
  target_include_directories(pycoop_binding PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cbuild/include)
  target_link_libraries(pycoop_binding PRIVATE Python::NumPy)
  target_compile_options(pycoop_binding PRIVATE -Wall -Wextra -Werror)
  if(SKBUILD)
    install(TARGETS pycoop_binding LIBRARY DESTINATION pycoop)
  endif()
endif()
add_subdirectory(cbuild/examples)
