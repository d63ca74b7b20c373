// Fuzzer of task files (tasks/NAME.yaml) as every command reads them: load_task_spec on a file, then the
// derived quantities that do not need a plant (control period, plant spec).

#include "exec/task_spec.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static mcv::fuzz::InputFile file(".yaml");
  try {
    const mcv::exec::TaskSpec t = mcv::exec::load_task_spec(file.write(mcv::fuzz::text_of(data, size)));
    (void)t.control_period();
    (void)t.plant_spec();
  } catch (const mcv::Error&) {
  }
  return 0;
}
