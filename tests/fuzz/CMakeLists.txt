# SPDX-License-Identifier: MIT
# Fuzzing the ARCOS decoder.
# - Always: a gtest that replays tests/fuzz/corpus/decoder/* through the same property
#   check the fuzzer runs, so CI keeps the corpus as a regression test.
# - With -DLINENAV_FUZZ=ON and clang: the libFuzzer target fuzz_arcos_decoder (`make fuzz`).
#   The codec sources are compiled into it directly so they carry the coverage
#   instrumentation.
linenav_add_gtest(NAME fuzz_corpus_replay_tests LABELS pioneer
  SOURCES corpus_replay_test.cpp decoder_fuzz_body.cpp
  DEPS linenav::pioneer)

if(LINENAV_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "LINENAV_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(codec_dir ${PROJECT_SOURCE_DIR}/drivers/pioneer)
  add_executable(fuzz_arcos_decoder decoder_fuzzer.cpp decoder_fuzz_body.cpp
                 ${codec_dir}/codec.cpp ${codec_dir}/model.cpp ${codec_dir}/sip.cpp)
  target_include_directories(fuzz_arcos_decoder PRIVATE ${LINENAV_INCLUDE_ROOT})
  target_compile_features(fuzz_arcos_decoder PRIVATE cxx_std_20)
  target_compile_options(fuzz_arcos_decoder PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_options(fuzz_arcos_decoder PRIVATE -fsanitize=fuzzer,address,undefined)
  linenav_target_warnings(fuzz_arcos_decoder)
endif()
