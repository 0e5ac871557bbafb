// The experiment report (issue 4, docs/results.md): reads the runner's CSV and writes the
// paper-style figures (PNG), its Tables 5 and 6, the Wilcoxon tests and a markdown summary.
#include <filesystem>
#include <fstream>
#include <iostream>

#include "hmr/process/command_line.hpp"
#include "study/plot.hpp"
#include "study/report.hpp"

namespace {

using hmr::report::Metric;

// One panel per fleet × deadline configuration (fleets in rows), one line per allocator.
hmr::plot::Figure figure(const hmr::report::Results& results, Metric metric) {
  hmr::plot::Figure f;
  f.title = metric == Metric::rejected ? "Average number of rejected requests (error bars: 95 % CI of the mean)"
                                       : "Average total penalty (error bars: 95 % CI of the mean)";
  f.x_label = "number of service requests |J|";
  f.y_label = metric == Metric::rejected ? "rejected requests" : "total penalty (s)";
  f.columns = static_cast<int>(results.deadlines().size());
  for (const auto& fleet : results.fleets())
    for (const auto& deadlines : results.deadlines()) {
      hmr::plot::Panel panel;
      panel.title = fleet + ", DD = " + deadlines;
      for (const auto& allocator : results.allocators()) {
        hmr::plot::Series s;
        s.label = allocator;
        for (const auto size : results.sizes()) {
          const auto summary = results.summary({fleet, deadlines, allocator, size}, metric);
          if (summary.n == 0) continue;
          s.x.push_back(static_cast<double>(size));
          s.y.push_back(summary.mean);
          s.error.push_back(summary.ci95);
        }
        if (!s.x.empty()) panel.series.push_back(std::move(s));
      }
      f.panels.push_back(std::move(panel));
    }
  return f;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out.flush()) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace

int main(int argc, char** argv) {
  std::string csv, out_dir = "report", note;
  hmr::CommandLine cli("hmr_report",
                       "Writes the experiment report from hmr_experiment's CSV: PNG figures of average penalty and\n"
                       "rejected requests against |J|, the paper's Tables 5 and 6, Wilcoxon tests, results.md.");
  cli.positional("RESULTS.csv", "The runner's results", csv, true);
  cli.option("out-dir", "DIR", "Folder for results.md, penalty.png, rejected.png, wilcoxon.csv", out_dir);
  cli.option("note", "TEXT", "A line quoted under the report's title, e.g. that it is a placeholder", note);
  cli.parse_or_exit(argc, argv);

  try {
    const hmr::report::Results results(hmr::read_results_csv(std::filesystem::path(csv)));
    if (results.run_count() == 0) throw std::runtime_error(csv + ": no runs");
    std::filesystem::create_directories(out_dir);
    const std::filesystem::path dir(out_dir);
    const hmr::report::Figures files;
    hmr::plot::write_png(figure(results, Metric::total_penalty), dir / files.penalty_png);
    hmr::plot::write_png(figure(results, Metric::rejected), dir / files.rejected_png);
    write_text(dir / files.wilcoxon_csv, hmr::report::wilcoxon_csv(results));
    const std::string source = std::filesystem::path(csv).filename().string();
    write_text(dir / "results.md", hmr::report::markdown(results, source, files, note));
    std::cout << "report of " << results.run_count() << " runs written to " << (dir / "results.md").string() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "hmr_report: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
