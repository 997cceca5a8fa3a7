// derivlab security: the DDS Security folder of a lab (CAs, governance, an identity per service
// and operator, the Cyclone profile), and re-signing its documents after an edit.
#include <iostream>
#include <memory>
#include <string>

#include "command.h"
#include "derivlab/security/security.h"

namespace derivlab::cli {
namespace {

const bool kRegistered = RegisterCommand("security", [](CLI::App& app) {
  CLI::App* sec = app.add_subcommand(
      "security", "DDS Security for the lab (Cyclone's built-in plugins): make and sign identities");
  sec->require_subcommand(1);

  auto init = std::make_shared<security::InitOptions>();
  CLI::App* sub = sec->add_subcommand(
      "init", "make DIR: identity and permissions CAs, governance, an identity with permissions "
              "per service and operator, and the Cyclone profile (needs openssl)");
  sub->add_option("dir", init->dir, "folder to create")->required();
  sub->add_option("--days", init->valid_days, "validity of certificates and permissions in days")
      ->capture_default_str();
  sub->add_option("--operator", init->operators,
                  "another operator identity (may write estimator control), besides \"operator\"; repeatable");
  sub->add_flag("--force", init->force, "overwrite the files of an existing DIR");
  sub->footer(
      "Then: derivlab lab up FILE --security DIR, and derivlab lab set-variant ... --security DIR "
      "--identity operator.\nEach process runs with DERIVLAB_SECURITY_IDENTITY=DIR/<identity> and "
      "CYCLONEDDS_URI=<network profile>,file://DIR/cyclonedds-secure.xml.");
  // Init checks --days and every --operator before it writes anything.
  sub->callback([init] { security::Init(*init, std::cout); });

  auto dir = std::make_shared<std::string>();
  sub = sec->add_subcommand("sign", "re-sign DIR/governance.xml and every DIR/<identity>/permissions.xml "
                                    "with the permissions CA after an edit");
  sub->add_option("dir", *dir, "folder made by security init")->required();
  sub->callback([dir] {
    for (const auto& f : security::Sign(*dir)) std::cout << "signed " << f.string() << '\n';
  });

  sub = sec->add_subcommand("roles", "list the identities security init makes and what each may publish");
  sub->callback([] {
    for (const security::Role& r : security::Roles()) {
      std::cout << r.name << ": " << r.description << "\n  publishes:";
      if (r.publish.empty()) std::cout << " nothing";
      for (const auto& t : r.publish) std::cout << ' ' << t;
      std::cout << "\n  subscribes: " << (r.subscribe ? "derivlab/*" : "nothing") << '\n';
    }
  });
});

}  // namespace
}  // namespace derivlab::cli
