cmake_minimum_required(VERSION 3.18)
project(pycoop VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# generated/ is written by `pycoop generate` only; cbuild/ holds the hand-written C.
file(GLOB PYCOOP_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cbuild/src/*.c)
add_library(pycoop SHARED
  ${CMAKE_CURRENT_SOURCE_DIR}/generated/pycoop_model.c
  ${CMAKE_CURRENT_SOURCE_DIR}/generated/pycoop_model_info.c
  ${PYCOOP_RUNTIME_SOURCES})
add_library(pycoop::pycoop ALIAS pycoop)
target_include_directories(pycoop PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cbuild/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/generated>
  $<INSTALL_INTERFACE:include/pycoop>)
target_compile_options(pycoop PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(pycoop PRIVATE m)
if(NOT SKBUILD)
  # a versioned library for system installs; the Python wheel carries one plain libpycoop.so
  set_target_properties(pycoop PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
endif()

if(SKBUILD)
  # Inside the Python wheel: the library and its manifest live in the pycoop package.
  install(TARGETS pycoop LIBRARY DESTINATION pycoop RUNTIME DESTINATION pycoop)
  install(FILES generated/manifest.json DESTINATION pycoop RENAME _manifest.json)
  install(FILES cbuild/include/pycoop.h generated/pycoop_model.h DESTINATION pycoop/include)
else()
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS pycoop EXPORT pycoopTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES cbuild/include/pycoop.h generated/pycoop_model.h
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pycoop)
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
add_subdirectory(cbuild/examples)
