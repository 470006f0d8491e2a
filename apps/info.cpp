// nefem info MODEL [--farfield box:K|sphere:K] [--allow-open] [--json]
#include <cstdio>
#include <iostream>
#include <memory>

#include "apps/commands.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/cad/summary.hpp"

namespace nefem::app {

void print_json(const nlohmann::json& j) {
  std::cout << j.dump(2) << std::endl;
}

namespace {

struct InfoOptions {
  std::string model;
  std::string farfield;
  bool allow_open = false;
  bool heal = false;
  bool nurbs = false;
  bool json = false;
};

nlohmann::json to_json(const cad::ModelSummary& s) {
  nlohmann::json j;
  j["model"] = s.name;
  j["faces"] = s.faces;
  j["edges"] = s.edges;
  j["degenerate_edges"] = s.degenerate_edges;
  j["vertices"] = s.vertices;
  j["solids"] = s.solids;
  j["surfaces"] = s.surfaces;
  j["curves"] = s.curves;
  j["distinct_curves"] = s.distinct_curves;
  j["min_curve_length"] = s.min_curve_length;
  j["max_curve_length"] = s.max_curve_length;
  j["volume"] = s.closed ? nlohmann::json(s.volume) : nlohmann::json(nullptr);
  j["area"] = s.area;
  j["max_edge_gap"] = s.max_edge_gap;
  j["closed"] = s.closed;
  j["healed_edges"] = s.healed_edges;
  j["max_gap_healed"] = s.max_gap_healed;
  j["reference"] = s.reference;
  j["reference_estimate"] = s.reference_estimate;
  j["size"] = s.size;
  j["bbox"] = {{"min", {s.bbox.lo.x(), s.bbox.lo.y(), s.bbox.lo.z()}},
               {"max", {s.bbox.hi.x(), s.bbox.hi.y(), s.bbox.hi.z()}}};
  return j;
}

void print_table(const cad::ModelSummary& s) {
  std::printf("%s\n", s.name.c_str());
  std::printf("  %-22s %d\n", "NURBS surfaces", s.surfaces);
  std::printf("  %-22s %d (%d distinct)\n", "curves", s.curves, s.distinct_curves);
  std::printf("  %-22s %d (%d solid%s)\n", "faces", s.faces, s.solids, s.solids == 1 ? "" : "s");
  std::printf("  %-22s %d (%d degenerate)\n", "edges", s.edges, s.degenerate_edges);
  std::printf("  %-22s %d\n", "vertices", s.vertices);
  std::printf("  %-22s %.10g\n", "min curve length", s.min_curve_length);
  std::printf("  %-22s %.10g\n", "max curve length", s.max_curve_length);
  if (s.closed)
    std::printf("  %-22s %.15g\n", "volume", s.volume);
  else
    std::printf("  %-22s %s\n", "volume", "- (open)");
  std::printf("  %-22s %.15g\n", "area", s.area);
  std::printf("  %-22s %.3g (largest distance between an edge and its pcurves)\n", "max edge gap",
              s.max_edge_gap);
  if (s.healed_edges > 0)
    std::printf("  %-22s %d (largest gap closed %.3g)\n", "healed edges", s.healed_edges,
                s.max_gap_healed);
  std::printf("  %-22s %s\n", "closed", s.closed ? "yes" : "no");
  if (s.closed_form)
    std::printf("  %-22s %s\n", "reference figures", s.reference.c_str());
  else
    std::printf("  %-22s %s (estimated error %.1e)\n", "reference figures", s.reference.c_str(),
                s.reference_estimate);
  std::printf("  %-22s %.6g (bounding-box diagonal, model units)\n", "size", s.size);
}

}  // namespace

void register_info(CLI::App& app, Commands& cmds) {
  auto opt = std::make_shared<InfoOptions>();
  CLI::App* sub =
      app.add_subcommand("info", "B-rep summary: surfaces, curves, lengths, volume, area");
  sub->add_option("model", opt->model,
                  "CAD file (.step/.stp/.iges/.igs/.brep/.brp) or builtin:NAME")
      ->required();
  sub->add_option("--farfield", opt->farfield, "flow domain inside box:K or sphere:K");
  sub->add_flag("--allow-open", opt->allow_open, "summarise an open shell (no volume)");
  sub->add_flag("--heal", opt->heal,
                "close the slits where faces disagree on an edge (see `nefem mesh --help`)");
  sub->add_flag("--nurbs", opt->nurbs, "convert every face and edge to NURBS first");
  sub->add_flag("--json", opt->json, "print one JSON object on stdout");
  sub->callback([opt, &cmds] {
    cmds.run = [opt] {
      cad::LoadOptions lo;
      lo.allow_open = opt->allow_open && opt->farfield.empty();
      lo.heal_gaps = opt->heal;
      lo.convert_to_nurbs = opt->nurbs;
      std::optional<cad::FarfieldSpec> ff;
      if (!opt->farfield.empty()) ff = cad::parse_farfield(opt->farfield);
      cad::Model m = cad::load_model(opt->model, lo);
      if (ff) m = cad::make_farfield(m, *ff);
      const cad::ModelSummary s = cad::summarize(m);
      if (opt->json)
        print_json(to_json(s));
      else
        print_table(s);
      return 0;
    };
  });
}

}  // namespace nefem::app
