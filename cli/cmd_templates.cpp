// mcverify templates [--yaml | --json]: the template catalogue, generated from the registry (never hand-written).

#include <iostream>
#include <memory>

#include "cli/command.h"
#include "controllers/template.h"

namespace {

struct Options {
  bool yaml = false;
  bool json = false;
};

void print_text() {
  for (const auto& t : mcv::controllers::template_registry()) {
    std::cout << t.name << " (" << mcv::controllers::to_string(t.category) << ", model: " << t.model_kind << ")\n  "
              << t.description << "\n";
    for (const auto& a : t.arguments) {
      std::cout << "  arg  " << a.name << ": " << a.type << (a.shape.empty() ? "" : " [" + a.shape + "]")
                << (a.default_value.empty() ? "" : " = " + a.default_value) << "  -- " << a.doc << "\n";
    }
    for (const auto& p : t.inputs) {
      std::cout << "  in   " << p.name << " [" << p.shape << "]" << (p.optional ? " (optional)" : "") << "  -- "
                << p.doc << "\n";
    }
    for (const auto& p : t.outputs) std::cout << "  out  " << p.name << " [" << p.shape << "]  -- " << p.doc << "\n";
    if (!t.obligations.empty()) {
      std::cout << "  obligations:";
      for (const auto& o : t.obligations) std::cout << " " << o;
      std::cout << "\n";
    }
    std::cout << "\n";
  }
}

MCV_REGISTER_COMMAND("templates", "Print the template catalogue (the registry designers choose from)",
                     [](CLI::App& sub) -> mcv::cli::RunFn {
                       auto opt = std::make_shared<Options>();
                       auto* yaml = sub.add_flag("--yaml", opt->yaml, "the YAML catalogue shown in prompts");
                       sub.add_flag("--json", opt->json, "machine-readable JSON")->excludes(yaml);
                       return [opt] {
                         if (opt->yaml) {
                           std::cout << mcv::controllers::catalogue_yaml();
                         } else if (opt->json) {
                           mcv::cli::emit_json(mcv::controllers::catalogue_json(), "");
                         } else {
                           print_text();
                         }
                         return 0;
                       };
                     });

}  // namespace
