// `lumiere register BUNDLE --out DIR`: registers the model onto the photo with
// the AprilTags and writes registration.json, index.png, mask.png and
// overlay.png.
#include <iomanip>
#include <iostream>

#include "app/commands.h"
#include "calib/register_bundle.h"
#include "cli/output.h"
#include "core/base/json_field.h"
#include "core/base/output_folder.h"
#include "core/base/text_file.h"

namespace lumiere {

CommandRun AddRegisterCommand(CLI::App& app) {
  struct Options {
    std::string bundle;
    std::string out;
    OutputFlags output;
    RegisterOptions register_options;
    std::string refine = "none";
    std::string reuse;
    bool force = false;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand("register", "Register the model onto the photo with the AprilTags");
  command->add_option("BUNDLE", options->bundle, "The bundle folder")->required();
  command->add_option("--out", options->out, "Output folder")->required();
  command->add_flag("--force", options->force,
                    "Replace --out even when it is a folder that is not an earlier lumiere output");
  command
      ->add_option("--refine-intrinsics", options->refine,
                   "Refine camera.json's intrinsics: 'focal', or 'full' (focal, principal point, k1, k2). "
                   "Without camera.json the focal length is refined")
      ->check(CLI::IsMember({"none", "focal", "full"}))
      ->capture_default_str();
  command
      ->add_option("--huber-px", options->register_options.registration.huber_px, "Robust loss scale, pixels")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option(
      "--registration", options->reuse,
      "Reuse an earlier registration.json (no detection): only the index map, mask and overlay are made");
  AddOutputFlags(command, &options->output,
                 "Print registration.json on stdout, with \"written\": the files written");
  return [options] {
    if (!options->reuse.empty()) options->register_options.reuse = options->reuse;
    options->register_options.refine_intrinsics = options->refine == "full"    ? IntrinsicsRefinement::kFull
                                                  : options->refine == "focal" ? IntrinsicsRefinement::kFocal
                                                                               : IntrinsicsRefinement::kNone;
    options->out =
        CheckOutputFolder("--out", options->out, {options->bundle, options->reuse}, options->force).string();
    const Bundle bundle = LoadBundle(options->bundle);
    PrintWarnings(options->output, bundle.warnings);
    const BundleRegistration r = RegisterBundle(bundle, options->register_options);
    StagedDir out(options->out);
    WriteRegistration(bundle, r, out.path());
    out.Commit();
    if (options->output.json) {
      nlohmann::json doc = RegistrationJson(bundle, r);
      doc["written"] = FilesUnder(options->out);
      PrintJson(doc);
      return 0;
    }
    if (options->output.quiet) return 0;
    const Registration& reg = r.registration;
    const Eigen::Vector3d centre = reg.cam_from_world.SourceOriginInTarget();
    std::cout << std::fixed << std::setprecision(3);
    if (r.from_known_pose) {
      std::cout << "registered from camera.json's known pose\n";
    } else if (!r.reused.empty()) {
      std::cout << "reused the registration in " << r.reused << " (RMS " << reg.rms_px
                << " px when it was made)\n";
    } else {
      std::cout << "registered " << bundle.frames[r.frame].file << ": RMS " << reg.rms_px << " px"
                << (reg.reliable ? "" : " (unreliable)") << ", camera at (" << centre.x() << ", "
                << centre.y() << ", " << centre.z() << ") m, from " << reg.initialisation << "\n";
      for (const DetectionPass& p : r.passes) {
        if (p.linear)
          std::cout << "  detection in linear light: " << p.found << " tag(s), corners of " << p.corners_from
                    << " taken from it, in " << std::setprecision(1) << p.milliseconds << " ms\n";
        else
          std::cout << "  detection at decimation " << std::setprecision(0) << p.decimate << ": " << p.found
                    << " tag(s) in " << std::setprecision(1) << p.milliseconds << " ms\n";
      }
      std::cout << std::setprecision(3);
      for (const TagFit& t : reg.tags)
        std::cout << "  tag " << t.id << ": " << (t.used ? "used" : "not used") << ", RMS " << t.rms_px
                  << " px" << (t.used ? "" : " (" + t.why + ")") << "\n";
      if (reg.intrinsics_refined != IntrinsicsRefinement::kNone)
        std::cout << "  intrinsics refined: fx " << reg.camera.fx << " fy " << reg.camera.fy << " cx "
                  << reg.camera.cx << " cy " << reg.camera.cy << " k1 " << reg.camera.distortion[0] << " k2 "
                  << reg.camera.distortion[1] << "\n";
    }
    for (const ShotPose& p : r.shots) {
      std::cout << "  shot " << p.shot << " (" << bundle.frames[p.frame].file << "): ";
      if (p.registered)
        std::cout << "RMS " << p.registration.rms_px << " px, " << std::setprecision(1) << p.moved_m * 1000
                  << " mm and " << std::setprecision(3) << p.turned_deg
                  << " degrees from the reference shot\n";
      else
        std::cout << "not registered (" << p.why << ")\n";
    }
    for (const std::string& note : reg.notes) std::cout << "  note: " << note << "\n";
    std::cout << "wrote " << options->out << "/{registration.json, index.png, mask.png, overlay.png}\n";
    return 0;
  };
}

}  // namespace lumiere
