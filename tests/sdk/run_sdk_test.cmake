# Installs nbv-bench into a scratch prefix, builds tests/sdk/example_gain against it with
# find_package(nbv_sdk), and runs a short episode that loads the result through --plugin-dir.
set(work ${BINARY_DIR}/sdk_test)
file(REMOVE_RECURSE ${work})
file(MAKE_DIRECTORY ${work})

function(step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(LAST_OUT "${out}${err}" PARENT_SCOPE)
endfunction()

step(${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${work}/prefix)
step(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/sdk/example_gain -B ${work}/build
     -DCMAKE_PREFIX_PATH=${work}/prefix -DCMAKE_BUILD_TYPE=Release)
step(${CMAKE_COMMAND} --build ${work}/build)
if(NOT EXISTS ${work}/build/nbv_gain_sdk_example.so)
  message(FATAL_ERROR "the out-of-tree plugin was not built")
endif()

# The installed binary finds its own plugins under <prefix>/lib/nbv_bench/plugins and ours
# through --plugin-dir.
step(${work}/prefix/bin/nbv-bench --plugin-dir ${work}/build plugins)
if(NOT LAST_OUT MATCHES "sdk_example_gain")
  message(FATAL_ERROR "nbv-bench plugins does not list the out-of-tree plugin:\n${LAST_OUT}")
endif()
step(${work}/prefix/bin/nbv-bench --plugin-dir ${work}/build -q run
     ${SOURCE_DIR}/scenes/ci_dock/run.yaml --steps 3 --set gain.type=sdk_example_gain
     --set gain.weight=2 --out ${work}/run)
file(READ ${work}/run/manifest.json manifest)
if(NOT manifest MATCHES "nbv_gain_sdk_example.so")
  message(FATAL_ERROR "manifest does not record the out-of-tree plugin")
endif()
file(READ ${work}/run/summary.json summary)
if(NOT summary MATCHES "sdk_example_gain")
  message(FATAL_ERROR "summary does not record the gain type")
endif()
message(STATUS "out-of-tree plugin built, listed and used in a run")
