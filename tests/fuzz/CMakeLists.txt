# libFuzzer targets (clang, -DOMNITUNE_FUZZ=ON; scripts/fuzz builds and runs them). One per
# reader of untrusted input; seed corpora in corpus/<name>/.
set(OMNITUNE_FUZZ_TARGETS csv manifest models deadzone controller robot plan bag runtime)
foreach(name IN LISTS OMNITUNE_FUZZ_TARGETS)
  add_executable(fuzz_${name} ${name}_fuzz.cc)
  target_link_libraries(fuzz_${name} PRIVATE omnitune::ident omnitune::tuning omnitune::plant)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(omnitune_fuzz_targets)
foreach(name IN LISTS OMNITUNE_FUZZ_TARGETS)
  add_dependencies(omnitune_fuzz_targets fuzz_${name})
endforeach()
