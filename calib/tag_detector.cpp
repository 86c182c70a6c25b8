#include "calib/tag_detector.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

extern "C" {
#include <apriltag.h>
#include <tag16h5.h>
#include <tag25h9.h>
#include <tag36h10.h>
#include <tag36h11.h>
#include <tagCircle21h7.h>
#include <tagCircle49h12.h>
#include <tagCustom48h12.h>
#include <tagStandard41h12.h>
#include <tagStandard52h13.h>
}

namespace lumiere {
namespace {

struct FamilyFunctions {
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

const std::map<std::string, FamilyFunctions>& Families() {
  static const std::map<std::string, FamilyFunctions> families = {
      {"tag36h11", {tag36h11_create, tag36h11_destroy}},
      {"tag36h10", {tag36h10_create, tag36h10_destroy}},
      {"tag25h9", {tag25h9_create, tag25h9_destroy}},
      {"tag16h5", {tag16h5_create, tag16h5_destroy}},
      {"tagCircle21h7", {tagCircle21h7_create, tagCircle21h7_destroy}},
      {"tagCircle49h12", {tagCircle49h12_create, tagCircle49h12_destroy}},
      {"tagCustom48h12", {tagCustom48h12_create, tagCustom48h12_destroy}},
      {"tagStandard41h12", {tagStandard41h12_create, tagStandard41h12_destroy}},
      {"tagStandard52h13", {tagStandard52h13_create, tagStandard52h13_destroy}},
  };
  return families;
}

}  // namespace

TagBitmap DrawTag(const std::string& family, int id) {
  const auto it = Families().find(family);
  if (it == Families().end()) throw std::invalid_argument("unknown tag family '" + family + "'");
  apriltag_family_t* f = it->second.create();
  if (id < 0 || uint32_t(id) >= f->ncodes) {
    it->second.destroy(f);
    throw std::invalid_argument("tag id " + std::to_string(id) + " is not in " + family);
  }
  image_u8_t* bitmap = apriltag_to_image(f, id);
  TagBitmap out;
  out.black_square_cells = f->width_at_border;
  out.cells.width = bitmap->width;
  out.cells.height = bitmap->height;
  for (int y = 0; y < bitmap->height; ++y)
    for (int x = 0; x < bitmap->width; ++x) out.cells.pixels.push_back(bitmap->buf[y * bitmap->stride + x]);
  // Debian's libapriltag does not export image_u8_destroy; this is what it does.
  std::free(bitmap->buf);
  std::free(bitmap);
  it->second.destroy(f);
  return out;
}

void TagDetectorOptions::Check() const {
  if (!Families().count(family)) throw std::invalid_argument("unknown tag family '" + family + "'");
  if (!(decimate >= 1.0 && decimate <= 8.0)) throw std::invalid_argument("decimate must be in [1, 8]");
  if (!(blur_sigma >= 0.0 && blur_sigma <= 10.0))
    throw std::invalid_argument("blur sigma must be in [0, 10] px");
  if (!(decode_sharpening >= 0.0 && decode_sharpening <= 10.0))
    throw std::invalid_argument("decode sharpening must be in [0, 10]");
  if (max_hamming < 0 || max_hamming > 3) throw std::invalid_argument("max hamming must be 0 to 3");
  if (threads < 1 || threads > 64) throw std::invalid_argument("threads must be 1 to 64");
}

struct TagDetector::Impl {
  apriltag_detector_t* detector = nullptr;
  apriltag_family_t* family = nullptr;
  FamilyFunctions functions{};
};

TagDetector::TagDetector(const TagDetectorOptions& options) : options_(options), impl_(new Impl) {
  options_.Check();
  impl_->functions = Families().at(options_.family);
  impl_->family = impl_->functions.create();
  impl_->detector = apriltag_detector_create();
  apriltag_detector_add_family_bits(impl_->detector, impl_->family, options_.max_hamming);
  impl_->detector->quad_decimate = float(options_.decimate);
  impl_->detector->quad_sigma = float(options_.blur_sigma);
  impl_->detector->refine_edges = options_.refine_edges;
  impl_->detector->decode_sharpening = options_.decode_sharpening;
  impl_->detector->nthreads = options_.threads;
}

TagDetector::~TagDetector() {
  apriltag_detector_destroy(impl_->detector);
  impl_->functions.destroy(impl_->family);
}

std::vector<TagDetection> TagDetector::Detect(const GreyImage& image) const {
  // Too small to hold a tag (kMinTagImageSide), or for the library's quad
  // detection, which reads outside images of a few pixels a side once
  // decimated (a 4 x 4 or 1 x 1000 image crashed it).
  const double side = std::min(image.width, image.height);
  if (side < kMinTagImageSide || side / options_.decimate < kMinTagImageSide / 2.0) return {};
  // The library reads but does not write the buffer.
  image_u8_t im{image.width, image.height, image.width, const_cast<uint8_t*>(image.pixels.data())};
  zarray_t* found = apriltag_detector_detect(impl_->detector, &im);
  std::vector<TagDetection> out;
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found, i, &d);
    TagDetection t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.margin = d->decision_margin;
    for (int c = 0; c < 4; ++c) t.corners[c] = {d->p[c][0] - 0.5, d->p[c][1] - 0.5};
    t.centre = {d->c[0] - 0.5, d->c[1] - 0.5};
    out.push_back(t);
  }
  apriltag_detections_destroy(found);
  std::sort(out.begin(), out.end(), [](const TagDetection& a, const TagDetection& b) {
    if (a.id != b.id) return a.id < b.id;
    for (int c = 0; c < 4; ++c) {
      if (a.corners[c].x() != b.corners[c].x()) return a.corners[c].x() < b.corners[c].x();
      if (a.corners[c].y() != b.corners[c].y()) return a.corners[c].y() < b.corners[c].y();
    }
    return false;
  });
  return out;
}

namespace {
std::atomic<bool> g_keep_detectors{false};
}  // namespace

void KeepTagDetectors(bool keep) { g_keep_detectors = keep; }

TagDetectorLease::TagDetectorLease(const TagDetectorOptions& options) {
  if (!g_keep_detectors) {
    own_ = std::make_unique<TagDetector>(options);
    detector_ = own_.get();
    return;
  }
  struct Kept {
    std::mutex use;
    std::unique_ptr<TagDetector> detector;
  };
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<Kept>> kept;
  char key[160];
  std::snprintf(key, sizeof key, "%s %.17g %.17g %d %.17g %d %d", options.family.c_str(), options.decimate,
                options.blur_sigma, int(options.refine_edges), options.decode_sharpening, options.max_hamming,
                options.threads);
  Kept* entry = nullptr;
  {
    std::lock_guard lock(mutex);
    std::unique_ptr<Kept>& slot = kept[key];
    if (!slot) slot = std::make_unique<Kept>();
    entry = slot.get();
  }
  lock_ = std::unique_lock(entry->use);
  if (!entry->detector) entry->detector = std::make_unique<TagDetector>(options);
  detector_ = entry->detector.get();
}

}  // namespace lumiere
