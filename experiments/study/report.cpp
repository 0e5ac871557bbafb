#include "report.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "hmr/eval/allocators.hpp"

namespace hmr::report {

namespace {

// Known names in their given order, then the rest alphabetically.
std::vector<std::string> ordered(const std::set<std::string>& present, const std::vector<std::string>& known) {
  std::vector<std::string> out;
  for (const auto& k : known)
    if (present.contains(k)) out.push_back(k);
  for (const auto& p : present)
    if (std::find(known.begin(), known.end(), p) == known.end()) out.push_back(p);
  return out;
}

std::string format(const char* pattern, double value) {
  char text[64];
  std::snprintf(text, sizeof text, pattern, value);
  return text;
}

const char* metric_name(Metric metric) {
  switch (metric) {
    case Metric::rejected: return "rejected";
    case Metric::total_penalty: return "total_penalty_s";
    case Metric::wall_ms: return "wall_ms";
  }
  return "?";
}

constexpr const char* reference_allocator = "hmr-odta";

}  // namespace

double metric_value(const RunRecord& r, Metric metric) {
  switch (metric) {
    case Metric::rejected: return static_cast<double>(r.rejected);
    case Metric::total_penalty: return r.total_penalty_s;
    case Metric::wall_ms: return r.wall_ms;
  }
  return 0;
}

Results::Results(std::vector<RunRecord> records) : records_(std::move(records)) {
  std::sort(records_.begin(), records_.end(), [](const auto& a, const auto& b) { return a.key < b.key; });
  for (std::size_t i = 1; i < records_.size(); ++i)
    if (records_[i].key == records_[i - 1].key) {
      const RunKey& k = records_[i].key;
      throw std::invalid_argument("run " + k.allocator + " " + k.fleet + " " + k.deadlines + " |J|=" +
                                  std::to_string(k.requests) + " run " + std::to_string(k.run) + " appears twice");
    }
  std::set<std::string> fleets, deadlines, allocators;
  std::set<std::size_t> sizes;
  for (const auto& r : records_) {
    fleets.insert(r.key.fleet);
    deadlines.insert(r.key.deadlines);
    allocators.insert(r.key.allocator);
    sizes.insert(r.key.requests);
  }
  fleets_ = ordered(fleets, {"er-ua", "ur-ua"});
  deadlines_ = ordered(deadlines, {"E", "2E", "5E-10E", "E-10E"});
  allocators_ = ordered(allocators, allocator_names());
  sizes_.assign(sizes.begin(), sizes.end());
}

std::vector<double> Results::values(const Cell& cell, Metric metric) const {
  // records_ is sorted by key, whose last fields are |J| and run: one cell is one contiguous run.
  const RunKey first{cell.allocator, cell.fleet, cell.deadlines, cell.requests, 0};
  std::vector<double> out;
  for (auto it = std::lower_bound(records_.begin(), records_.end(), first,
                                  [](const RunRecord& r, const RunKey& k) { return r.key < k; });
       it != records_.end() && it->key.allocator == cell.allocator && it->key.fleet == cell.fleet &&
       it->key.deadlines == cell.deadlines && it->key.requests == cell.requests;
       ++it)
    out.push_back(metric_value(*it, metric));
  return out;
}

stats::Summary Results::summary(const Cell& cell, Metric metric) const {
  return stats::summarize(values(cell, metric));
}

std::optional<double> Results::range_mean(const std::string& fleet, const std::string& deadlines,
                                          const std::string& allocator, SizeRange range, Metric metric) const {
  double sum = 0;
  std::size_t sizes = 0;
  for (const auto size : sizes_) {
    if (size < range.lo || size > range.hi) continue;
    const stats::Summary s = summary({fleet, deadlines, allocator, size}, metric);
    if (s.n == 0) continue;
    sum += s.mean;
    ++sizes;
  }
  if (sizes == 0) return std::nullopt;
  return sum / static_cast<double>(sizes);
}

std::pair<std::vector<double>, std::vector<double>> Results::paired(const std::string& fleet,
                                                                    const std::string& deadlines,
                                                                    const Comparison& c, SizeRange range,
                                                                    Metric metric) const {
  std::map<std::pair<std::size_t, std::uint64_t>, double> reference;
  for (const auto& r : records_)
    if (r.key.allocator == c.reference && r.key.fleet == fleet && r.key.deadlines == deadlines &&
        r.key.requests >= range.lo && r.key.requests <= range.hi)
      reference.emplace(std::pair{r.key.requests, r.key.run}, metric_value(r, metric));
  std::pair<std::vector<double>, std::vector<double>> out;
  for (const auto& r : records_) {
    if (r.key.allocator != c.other || r.key.fleet != fleet || r.key.deadlines != deadlines) continue;
    const auto it = reference.find({r.key.requests, r.key.run});
    if (it == reference.end()) continue;
    out.first.push_back(metric_value(r, metric));
    out.second.push_back(it->second);
  }
  return out;
}

std::vector<Comparison> Results::comparisons() const {
  std::vector<Comparison> out;
  const auto has = [&](const std::string& a) {
    return std::find(allocators_.begin(), allocators_.end(), a) != allocators_.end();
  };
  if (!has(reference_allocator)) return out;
  for (const auto& a : allocators_)
    if (a != reference_allocator) out.push_back({a, reference_allocator});
  if (has("eepi") && has("ga-mr")) out.push_back({"eepi", "ga-mr"});
  return out;
}

std::optional<double> Results::percent_difference(const std::string& fleet, const std::string& deadlines,
                                                  const Comparison& c, SizeRange range, Metric metric) const {
  const auto other = range_mean(fleet, deadlines, c.other, range, metric);
  const auto reference = range_mean(fleet, deadlines, c.reference, range, metric);
  if (!other || !reference) return std::nullopt;
  return stats::percent_difference(*other, *reference);
}

std::optional<stats::WilcoxonResult> Results::wilcoxon(const std::string& fleet, const std::string& deadlines,
                                                       const Comparison& c, SizeRange range, Metric metric) const {
  const auto [x, y] = paired(fleet, deadlines, c, range, metric);
  if (x.empty()) return std::nullopt;
  return stats::wilcoxon_signed_rank(x, y);
}

std::optional<double> paper_percent_difference(Metric metric, const std::string& deadlines, const Comparison& c,
                                               const std::string& fleet, SizeRange range) {
  // Tables 5 and 6 as printed: per deadline configuration, rows EEPI vs GA-MR, EEPI vs HMR-ODTA,
  // GA-MR vs HMR-ODTA; columns UR-UA 40-160, UR-UA 160-280, ER-UA 40-160, ER-UA 160-280.
  using Block = std::array<std::array<double, 4>, 3>;
  static const std::map<std::string, Block> table5{
      {"E", {{{12.14, 15.91, 34.34, 13.22}, {51.81, 42.21, 63.32, 48.09}, {40.30, 26.74, 30.64, 35.44}}}},
      {"2E", {{{40.98, 27.84, 38.66, 28.10}, {120.15, 75.61, 122.35, 83.77}, {90.28, 50.42, 94.91, 59.15}}}},
      {"5E-10E", {{{29.91, 19.86, 26.33, 14.26}, {114.90, 81.22, 118.89, 89.31}, {92.98, 63.94, 100.42, 77.51}}}},
      {"E-10E", {{{31.98, 16.74, 44.81, 19.71}, {116.20, 64.15, 127.76, 97.23}, {92.85, 48.72, 96.80, 81.42}}}}};
  static const std::map<std::string, Block> table6{
      {"E", {{{33.19, 38.89, 34.43, 24.46}, {71.74, 32.94, 80.47, 73.23}, {99.03, 69.60, 107.45, 93.50}}}},
      {"2E", {{{33.88, 26.29, 22.30, 19.29}, {63.89, 85.04, 84.37, 73.30}, {92.75, 105.43, 101.88, 89.43}}}},
      {"5E-10E", {{{44.36, 16.30, 25.87, 13.19}, {55.10, 36.37, 79.33, 58.58}, {93.73, 51.91, 100.07, 70.41}}}},
      {"E-10E", {{{69.34, 50.44, 27.61, 11.79}, {55.57, 49.79, 73.17, 59.80}, {113.93, 94.31, 95.93, 70.35}}}}};
  if (metric == Metric::wall_ms) return std::nullopt;
  const auto& table = metric == Metric::rejected ? table5 : table6;
  const auto block = table.find(deadlines);
  if (block == table.end()) return std::nullopt;
  int row = -1;
  if (c.other == "eepi" && c.reference == "ga-mr") row = 0;
  if (c.other == "eepi" && c.reference == "hmr-odta") row = 1;
  if (c.other == "ga-mr" && c.reference == "hmr-odta") row = 2;
  int column = fleet == "ur-ua" ? 0 : fleet == "er-ua" ? 2 : -1;
  if (range.lo == 160 && range.hi == 280) column += 1;
  else if (range.lo != 40 || range.hi != 160) column = -1;
  if (row < 0 || column < 0) return std::nullopt;
  return block->second[static_cast<std::size_t>(row)][static_cast<std::size_t>(column)];
}

namespace {

// Tables 5/6 put UR-UA first.
std::vector<std::string> table_fleets(const Results& results) {
  std::vector<std::string> out;
  for (const char* f : {"ur-ua", "er-ua"})
    if (std::find(results.fleets().begin(), results.fleets().end(), f) != results.fleets().end()) out.push_back(f);
  for (const auto& f : results.fleets())
    if (f != "ur-ua" && f != "er-ua") out.push_back(f);
  return out;
}

// Ours, then the paper's rows we have no data for, so its figures are always there to compare.
std::vector<Comparison> table_comparisons(const Results& results) {
  std::vector<Comparison> rows = results.comparisons();
  for (const Comparison& paper : {Comparison{"eepi", "ga-mr"}, Comparison{"eepi", "hmr-odta"},
                                  Comparison{"ga-mr", "hmr-odta"}})
    if (std::none_of(rows.begin(), rows.end(), [&](const Comparison& c) { return c.label() == paper.label(); }))
      rows.push_back(paper);
  return rows;
}

// Tables 5/6's form: a row per deadline configuration and comparison, a column per fleet and range.
void comparison_table(std::ostringstream& md, const Results& results, const std::vector<Comparison>& rows,
                      const std::function<std::string(const std::string& fleet, const std::string& deadlines,
                                                      const Comparison&, SizeRange)>& cell) {
  const auto fleets = table_fleets(results);
  md << "| deadlines | comparison |";
  for (const auto& f : fleets)
    for (const auto& r : paper_ranges()) md << ' ' << f << ' ' << r.label() << " |";
  md << "\n|---|---|";
  for (std::size_t i = 0; i < fleets.size() * paper_ranges().size(); ++i) md << "---:|";
  md << '\n';
  for (const auto& d : results.deadlines())
    for (const auto& c : rows) {
      md << "| " << d << " | " << c.label() << " |";
      for (const auto& f : fleets)
        for (const auto& r : paper_ranges()) md << ' ' << cell(f, d, c, r) << " |";
      md << '\n';
    }
}

void percentage_table(std::ostringstream& md, const Results& results, Metric metric) {
  comparison_table(md, results, table_comparisons(results),
                   [&](const std::string& f, const std::string& d, const Comparison& c, SizeRange r) {
                     const auto ours = results.percent_difference(f, d, c, r, metric);
                     const auto paper = paper_percent_difference(metric, d, c, f, r);
                     return (ours ? format("%+.2f", *ours) : "n/a") +
                            (paper ? " (" + format("%.2f", *paper) + ")" : "");
                   });
}

void wilcoxon_table(std::ostringstream& md, const Results& results, Metric metric) {
  comparison_table(md, results, results.comparisons(),
                   [&](const std::string& f, const std::string& d, const Comparison& c, SizeRange r) {
                     const auto w = results.wilcoxon(f, d, c, r, metric);
                     if (!w) return std::string("n/a");
                     if (w->n == 0) return std::string("all equal");
                     return format("%.2g", w->p_value) + (w->p_value < significance_level ? " **yes**" : " no");
                   });
}

std::string cell_text(const stats::Summary& s, const char* pattern) {
  if (s.n == 0) return "";
  return format(pattern, s.mean) + " ± " + format(pattern, s.ci95);
}

template <typename Items>
std::string join(const Items& items) {
  std::string out;
  for (const auto& i : items) {
    std::ostringstream s;
    s << i;
    out += (out.empty() ? "" : ", ") + s.str();
  }
  return out;
}

// "3" when every cell that ran has 3 runs, else "2-3".
std::string runs_per_cell(const Results& results) {
  std::size_t fewest = 0, most = 0;
  bool first = true;
  for (const auto& f : results.fleets())
    for (const auto& d : results.deadlines())
      for (const auto& a : results.allocators())
        for (const auto size : results.sizes()) {
          const std::size_t n = results.values({f, d, a, size}, Metric::rejected).size();
          if (n == 0) continue;
          fewest = first ? n : std::min(fewest, n);
          most = std::max(most, n);
          first = false;
        }
  return fewest == most ? std::to_string(most) : std::to_string(fewest) + "-" + std::to_string(most);
}

void title_section(std::ostringstream& md, const Results& results, const std::string& source,
                   const std::string& note) {
  md << "# Experiment results\n\n";
  if (!note.empty()) md << "> " << note << "\n\n";
  md << "Generated by `hmr_report` from `" << source << "`: " << results.run_count() << " runs; fleets "
     << join(results.fleets()) << "; deadlines " << join(results.deadlines()) << "; |J| " << join(results.sizes())
     << "; " << runs_per_cell(results) << " runs per cell; allocators " << join(results.allocators()) << ".\n\n";
  if (results.comparisons().empty())
    md << "Only " << join(results.allocators())
       << " ran: the percentage differences below show only the paper's figures, and there are no Wilcoxon tests, "
          "until other allocators run.\n\n";
}

void figures_section(std::ostringstream& md, const Figures& figures) {
  md << "## Figures\n\n"
     << "Like the paper's figures (\"average penalty\" and \"average number of rejected requests\" against |J|): "
        "one panel per fleet and deadline configuration, one line per allocator. The penalty is a run's total "
        "(eq. 10, seconds), averaged over runs; error bars are the 95 % confidence interval of the mean (Student t "
        "over the runs).\n\n"
     << "![Average total penalty against |J|](" << figures.penalty_png << ")\n\n"
     << "![Average rejected requests against |J|](" << figures.rejected_png << ")\n\n";
}

void averages_section(std::ostringstream& md, const Results& results) {
  md << "## Averages\n\nMean ± 95 % confidence half-width over the runs: rejected requests, total penalty (s).\n\n"
     << "| fleet | deadlines | \\|J\\| |";
  for (const auto& a : results.allocators()) md << ' ' << a << " rejected | " << a << " penalty (s) |";
  md << "\n|---|---|---:|";
  for (std::size_t i = 0; i < results.allocators().size(); ++i) md << "---:|---:|";
  md << '\n';
  for (const auto& f : results.fleets())
    for (const auto& d : results.deadlines())
      for (const auto size : results.sizes()) {
        md << "| " << f << " | " << d << " | " << size << " |";
        for (const auto& a : results.allocators())
          md << ' ' << cell_text(results.summary({f, d, a, size}, Metric::rejected), "%.1f") << " | "
             << cell_text(results.summary({f, d, a, size}, Metric::total_penalty), "%.0f") << " |";
        md << '\n';
      }
}

void percentages_section(std::ostringstream& md, const Results& results) {
  md << "\n## Percentage differences (the paper's Tables 5 and 6)\n\n"
     << "\"A vs B\" is (A − B) / ((A + B) / 2) × 100 of the two allocators' mean over the range's sizes (each "
        "size's "
        "mean over its runs, sizes weighted alike; 160 is in both ranges, as in the paper): positive when B is lower "
        "(better). In parentheses the paper's figure, which it prints unsigned; the paper has only EEPI, GA-MR and "
        "HMR-ODTA; n/a: an allocator has no runs in the range.\n\n"
     << "### Table 5: rejected requests\n\n";
  percentage_table(md, results, Metric::rejected);
  md << "\n### Table 6: total penalty\n\n";
  percentage_table(md, results, Metric::total_penalty);
}

void wilcoxon_section(std::ostringstream& md, const Results& results, const Figures& figures) {
  md << "\n## Wilcoxon signed-rank tests\n\n"
     << "Two-tailed, paired by scenario (|J| and run: the same requests for both allocators), at "
     << format("%.0f", significance_level * 100)
     << " %: each cell is the p-value and whether the difference is significant. Exact null distribution when "
        "fewer than 50 pairs differ and no differences tie, else the normal approximation with tie and continuity "
        "corrections (as R's `wilcox.test(paired = TRUE)`); pairs with equal values are dropped. Statistics (V, n, z) "
        "in `"
     << figures.wilcoxon_csv
     << "`.\n\nThe paper tested 40-160 requests and found HMR-ODTA significantly better everywhere except one "
        "case: the average penalty of UR-UA with DD = 2E.\n\n"
     << "### Rejected requests\n\n";
  wilcoxon_table(md, results, Metric::rejected);
  md << "\n### Total penalty\n\n";
  wilcoxon_table(md, results, Metric::total_penalty);
}

void wall_time_section(std::ostringstream& md, const Results& results) {
  md << "\n## Wall time\n\nMean wall time of one run's simulation (ms), all fleets and deadline configurations "
        "together.\n\n| \\|J\\| |";
  for (const auto& a : results.allocators()) md << ' ' << a << " |";
  md << "\n|---:|";
  for (std::size_t i = 0; i < results.allocators().size(); ++i) md << "---:|";
  md << '\n';
  for (const auto size : results.sizes()) {
    md << "| " << size << " |";
    for (const auto& a : results.allocators()) {
      std::vector<double> walls;
      for (const auto& f : results.fleets())
        for (const auto& d : results.deadlines()) {
          const auto v = results.values({f, d, a, size}, Metric::wall_ms);
          walls.insert(walls.end(), v.begin(), v.end());
        }
      md << ' ' << (walls.empty() ? "" : format("%.1f", stats::summarize(walls).mean)) << " |";
    }
    md << '\n';
  }
}

}  // namespace

std::string markdown(const Results& results, const std::string& source, const Figures& figures,
                     const std::string& note) {
  std::ostringstream md;
  title_section(md, results, source, note);
  figures_section(md, figures);
  averages_section(md, results);
  percentages_section(md, results);
  wilcoxon_section(md, results, figures);
  wall_time_section(md, results);
  return md.str();
}

std::string wilcoxon_csv(const Results& results) {
  std::ostringstream csv;
  csv << "metric,fleet,deadlines,other,reference,range,pairs,nonzero,v,z,p_value,exact,significant\n";
  for (const Metric metric : {Metric::rejected, Metric::total_penalty})
    for (const auto& f : results.fleets())
      for (const auto& d : results.deadlines())
        for (const auto& c : results.comparisons())
          for (const auto& r : paper_ranges()) {
            const auto pairs = results.paired(f, d, c, r, metric).first.size();
            const auto w = results.wilcoxon(f, d, c, r, metric);
            if (!w) continue;
            csv << metric_name(metric) << ',' << f << ',' << d << ',' << c.other << ',' << c.reference << ','
                << r.label() << ',' << pairs << ',' << w->n << ',' << w->v << ',' << format("%.4f", w->z) << ','
                << format("%.6g", w->p_value) << ',' << (w->exact ? "yes" : "no") << ','
                << (w->p_value < significance_level ? "yes" : "no") << '\n';
          }
  return csv.str();
}

}  // namespace hmr::report
