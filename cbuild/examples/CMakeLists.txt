# The example real-time loop, pycoop_rt_loop (rt_loop.c + the params-file reader + SHA-256).
# Included from the top-level CMakeLists.txt with add_subdirectory(cbuild/examples).
add_executable(pycoop_rt_loop rt_loop.c params_file.c sha256.c)
target_link_libraries(pycoop_rt_loop PRIVATE pycoop pycoop_planar m ${CMAKE_DL_LIBS})
set_target_properties(pycoop_rt_loop PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(pycoop_rt_loop PRIVATE -Wall -Wextra -pedantic -Werror)
# clock_nanosleep/clock_gettime live in librt on glibc < 2.17
find_library(PYCOOP_LIBRT rt)
if(PYCOOP_LIBRT)
  target_link_libraries(pycoop_rt_loop PRIVATE ${PYCOOP_LIBRT})
endif()

if(SKBUILD)
  # the wheel: pycoop/bin/pycoop_rt_loop beside pycoop/libpycoop.so
  set_target_properties(pycoop_rt_loop PROPERTIES INSTALL_RPATH "$ORIGIN/..:$ORIGIN/../models/planar")
  install(TARGETS pycoop_rt_loop RUNTIME DESTINATION pycoop/bin)
else()
  include(GNUInstallDirs)
  set_target_properties(pycoop_rt_loop PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  install(TARGETS pycoop_rt_loop RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
