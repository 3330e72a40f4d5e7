// BVH files (formats/subject/bvh.h) the way mc-import reads them: ParseBvh,
// then the model and the poses of what parsed.

#include "formats/subject/bvh.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = mc::fuzz::Text(data, size);
  mc::fuzz::Expect([&] {
    const mc::BvhFile bvh = mc::ParseBvh(text, "fuzz.bvh");
    const mc::Model model = mc::ModelFromBvh(bvh);
    mc::PoseFromBvhMotion(bvh, model, 0.01);
    mc::BvhTranslationNotes(bvh);
  });
  return 0;
}
