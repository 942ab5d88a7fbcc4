# One test executable per part; each part's tests live in tests/<part>/ and mirror its sources.
#
# The test sources compile at -O1 in optimised builds: the code under test is the libraries,
# built with the project's flags (-O3 in Release); -O3 on the tests' own TUs (GoogleTest macros,
# reference algorithms) costs ~35 % more compile time (38 -> 25 s for simulate_test.cpp) and
# two thirds of a Release build's compile time is tests. The sanitizer build is -O1 throughout.
# At -O1 GCC 12 reports Eigen's fixed-size temporaries as maybe-uninitialized (false positives,
# inside Eigen's DenseStorage copy): silenced for the tests' TUs.
add_compile_options($<$<CONFIG:Release,RelWithDebInfo>:-O1>
                    $<$<AND:$<CONFIG:Release,RelWithDebInfo>,$<CXX_COMPILER_ID:GNU>>:-Wno-maybe-uninitialized>)
foreach(part core urdf meshconv contact render api server deploy browser docs)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
