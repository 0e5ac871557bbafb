// How a fleet process joins DDS, from its command line: with DDS Security (`--dds-security DIR`,
// the fleet's credentials folder, deploy/dds-security/make-fleet-credentials.sh) or, only when
// told so, plain (`--insecure`). One of them is required: a process that would join the fleet's
// domain unauthenticated and unencrypted says so on its command line (docs/security.md).
#pragma once

#include <string>

#include "hmr/process/command_line.hpp"

namespace hmr {

struct DdsJoin {
  std::string security_dir;  // empty with --insecure
  bool insecure = false;
};

// Adds --dds-security DIR and --insecure to `cli`; `who` names the process's own credentials
// (DIR/<who>/) in the help text.
void add_dds_join_options(CommandLine& cli, const std::string& who, DdsJoin& join);
// After parsing: exits 2 (usage_error) unless exactly one of the two was given.
void require_dds_join_choice(const CommandLine& cli, const DdsJoin& join);

}  // namespace hmr
