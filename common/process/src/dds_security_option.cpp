#include "hmr/process/dds_security_option.hpp"

namespace hmr {

void add_dds_join_options(CommandLine& cli, const std::string& who, DdsJoin& join) {
  cli.option("dds-security", "DIR",
             "Join the domain with DDS Security: authenticated, encrypted, access-controlled, with " + who +
                 "'s\n      credentials in DIR (deploy/dds-security/make-fleet-credentials.sh; docs/security.md)",
             join.security_dir);
  cli.flag("insecure",
           "Join the domain with plain DDS instead: anyone on the network reads and writes the fleet's topics\n"
           "      (one of --dds-security and --insecure is required)",
           join.insecure);
}

void require_dds_join_choice(const CommandLine& cli, const DdsJoin& join) {
  if (join.insecure && !join.security_dir.empty()) cli.usage_error("give --dds-security DIR or --insecure, not both");
  if (!join.insecure && join.security_dir.empty())
    cli.usage_error("give --dds-security DIR (the fleet's DDS Security credentials, docs/security.md) or, to join "
                    "the domain with plain DDS, --insecure");
}

}  // namespace hmr
