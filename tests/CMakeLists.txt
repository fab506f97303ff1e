# One GoogleTest executable per module folder (tests/<module>/*.cpp), linked against that module only,
# so each suite builds as soon as its module does. CTest runs them all.
find_package(GTest REQUIRED)
include(GoogleTest)
get_filename_component(CANDELA_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)

# LABELS no-lsan: tests whose processes run Open MPI or SDL/X11. Those libraries keep allocations
# until exit in code without frame pointers (and unload plugins), so LeakSanitizer cannot tell their
# leaks from Candela's; scripts/test.sh --sanitize runs these with ASan and UBSan but without LSan.
function(candela_test_suite dir lib)
  cmake_parse_arguments(S "" "" "LABELS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  set(exe candela_tests_${dir})
  add_executable(${exe} ${srcs} ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cpp)
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${exe} PRIVATE ${CANDELA_WARNINGS} -Wno-old-style-cast)
  target_link_libraries(${exe} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${exe} PRIVATE
    CANDELA_SHARED_DIR="${CANDELA_SHARED_DIR}"
    CANDELA_BINARY="${CMAKE_BINARY_DIR}/candela"
    CANDELA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  if(S_LABELS)
    gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900 LABELS ${S_LABELS})
  else()
    gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900)
  endif()
endfunction()

candela_test_suite(core candela_core)
candela_test_suite(scene candela_scene)
candela_test_suite(export candela_export)
candela_test_suite(film candela_film)
candela_test_suite(materials candela_materials)
candela_test_suite(lights candela_lights)
candela_test_suite(accel candela_accel)
candela_test_suite(integrators candela_render)
candela_test_suite(render candela_app)
candela_test_suite(cli candela_render)
candela_test_suite(generate candela_app)
candela_test_suite(dist candela_app LABELS no-lsan)

# The viewer under Xvfb with real input events (tests/viewer/test_viewer.sh).
add_test(NAME viewer.xvfb_input_screenshot COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer/test_viewer.sh ${CMAKE_BINARY_DIR}/candela)
set_tests_properties(viewer.xvfb_input_screenshot PROPERTIES TIMEOUT 300 LABELS no-lsan)
# The viewer on a scene lit by a sun and a sky: IGI and path tracing (tests/viewer/test_viewer_daylight.sh).
add_test(NAME viewer.xvfb_daylight COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer/test_viewer_daylight.sh ${CMAKE_BINARY_DIR}/candela ${CANDELA_SHARED_DIR}/scenes)
set_tests_properties(viewer.xvfb_daylight PROPERTIES TIMEOUT 300 LABELS no-lsan)
# The same viewer on three ranks (tests/viewer/test_viewer_mpi.sh).
add_test(NAME viewer.mpi_xvfb_screenshots COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer/test_viewer_mpi.sh ${CMAKE_BINARY_DIR}/candela)
set_tests_properties(viewer.mpi_xvfb_screenshots PROPERTIES TIMEOUT 300 LABELS no-lsan)

# The source's shape (docs/ARCHITECTURE.md): no function in src/ over 120 lines, no source file over 700;
# and the checker itself on made-up sources it must pass and fail.
add_test(NAME shape.function_and_file_sizes COMMAND python3 ${CMAKE_SOURCE_DIR}/scripts/shape_check.py ${CMAKE_SOURCE_DIR}/src)
add_test(NAME shape.checker_self_test COMMAND python3 ${CMAKE_SOURCE_DIR}/scripts/shape_check.py --self-test)
