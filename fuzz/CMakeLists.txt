# The libFuzzer targets, one per reader (docs/RELIABILITY.md, "Fuzzing"). Built by scripts/fuzz.sh.
set(CANDELA_FUZZERS
  fuzz_obj:candela_scene
  fuzz_gltf:candela_scene
  fuzz_json_scene:candela_scene
  fuzz_estimate:candela_lights
  fuzz_image:candela_film)
add_custom_target(candela_fuzzers)
foreach(entry ${CANDELA_FUZZERS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 lib)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_compile_options(${name} PRIVATE ${CANDELA_WARNINGS})
  target_link_libraries(${name} PRIVATE ${lib})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(candela_fuzzers ${name})
endforeach()
