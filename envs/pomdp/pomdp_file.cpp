#include "envs/pomdp/pomdp_file.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <unordered_set>

#include "core/error.h"
#include "core/files.h"

namespace metarl {
namespace {

struct Token {
  std::string text;
  int line;
};

const char* const kKeywords[] = {"discount", "values", "states", "actions", "observations", "start", "T", "O", "R"};

bool is_keyword(const std::string& s) {
  for (const char* k : kKeywords)
    if (s == k) return true;
  return false;
}

bool is_integer(const std::string& s) {
  if (s.empty() || s.size() > 9) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

// A finite decimal number ("0.85", "-100", "1e-3", ".5"); rejects "nan", "inf", hex floats.
bool parse_number(const std::string& s, double* out) {
  if (s.empty() || s.size() > 64) return false;
  bool digit = false;
  for (char c : s) {
    if (c >= '0' && c <= '9') {
      digit = true;
    } else if (c != '+' && c != '-' && c != '.' && c != 'e' && c != 'E') {
      return false;
    }
  }
  if (!digit) return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

std::vector<Token> tokenize(const std::string& text, const std::string& name) {
  std::vector<Token> out;
  int line = 1;
  std::string cur;
  bool comment = false;
  auto flush = [&] {
    if (!cur.empty()) out.push_back({cur, line});
    cur.clear();
  };
  for (char c : text) {
    if (c == '\n') {
      flush();
      comment = false;
      ++line;
      continue;
    }
    if (comment) continue;
    if (c == '#') {
      flush();
      comment = true;
    } else if (c == ':') {
      flush();
      out.push_back({":", line});
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      flush();
    } else {
      if (cur.size() >= kPomdpMaxTokenChars)
        throw Error(name + ":" + std::to_string(line) + ": a token longer than " + std::to_string(kPomdpMaxTokenChars) +
                    " characters (not a .POMDP file?)");
      cur += c;
    }
  }
  flush();
  return out;
}

class Parser {
 public:
  Parser(const std::string& text, std::string name) : tokens_(tokenize(text, name)), name_(std::move(name)) {
    m_.file = name_;
  }

  PomdpModel parse() {
    bool have_discount = false, have_values = false, have_start = false;
    while (pos_ < tokens_.size()) {
      const Token& tok = tokens_[pos_];
      if (tok.text == "discount") {
        if (have_discount) fail(tok.line, "`discount:` declared twice");
        ++pos_;
        expect_colon();
        const Token v = next("a discount in [0, 1]");
        if (!parse_number(v.text, &m_.discount) || m_.discount < 0.0 || m_.discount > 1.0)
          fail(v.line, "expected a discount in [0, 1], got '" + v.text + "'");
        have_discount = true;
      } else if (tok.text == "values") {
        if (have_values) fail(tok.line, "`values:` declared twice");
        ++pos_;
        expect_colon();
        const Token v = next("reward or cost");
        if (v.text != "reward" && v.text != "cost") fail(v.line, "expected reward or cost, got '" + v.text + "'");
        costs_ = v.text == "cost";
        have_values = true;
      } else if (tok.text == "states" || tok.text == "actions" || tok.text == "observations") {
        auto& names = tok.text == "states" ? m_.states : tok.text == "actions" ? m_.actions : m_.observations;
        if (!names.empty()) fail(tok.line, "`" + tok.text + ":` declared twice");
        if (allocated_) fail(tok.line, "`" + tok.text + ":` must come before the T:, O:, R: entries");
        ++pos_;
        expect_colon();
        names = parse_names(tok.text);
      } else if (tok.text == "start") {
        if (entries_started_) fail(tok.line, "`start` must come before the T:, O:, R: entries");
        if (have_start) fail(tok.line, "`start` declared twice");
        allocate(tok.line);
        parse_start();
        have_start = true;
      } else if (tok.text == "T" || tok.text == "O" || tok.text == "R") {
        allocate(tok.line);
        if (!have_start) m_.start = Eigen::VectorXd::Constant(m_.num_states(), 1.0 / m_.num_states());
        have_start = true;
        entries_started_ = true;
        if (tok.text == "T") parse_transition();
        if (tok.text == "O") parse_observation();
        if (tok.text == "R") parse_reward();
      } else {
        fail(tok.line,
             "expected a header line (discount:, values:, states:, actions:, observations:, start:) or a T:, O:, R: "
             "entry, got '" +
                 tok.text + "'");
      }
    }
    const int end_line = tokens_.empty() ? 1 : tokens_.back().line;
    if (!have_discount) fail(end_line, "no `discount:` line");
    allocate(end_line);
    if (!have_start) m_.start = Eigen::VectorXd::Constant(m_.num_states(), 1.0 / m_.num_states());
    check_distributions();
    if (costs_)
      for (auto& per_state : m_.reward)
        for (auto& r : per_state) r = -r;
    return std::move(m_);
  }

 private:
  [[noreturn]] void fail(int line, const std::string& what) const {
    throw Error(name_ + ":" + std::to_string(line) + ": " + what);
  }

  int current_line() const {
    if (pos_ < tokens_.size()) return tokens_[pos_].line;
    return tokens_.empty() ? 1 : tokens_.back().line;
  }

  Token next(const std::string& expected) {
    if (pos_ >= tokens_.size()) fail(current_line(), "expected " + expected + ", got the end of the file");
    return tokens_[pos_++];
  }

  bool peek_is(const std::string& text) const { return pos_ < tokens_.size() && tokens_[pos_].text == text; }

  void expect_colon() {
    const Token t = next("':'");
    if (t.text != ":") fail(t.line, "expected ':', got '" + t.text + "'");
  }

  std::vector<std::string> parse_names(const std::string& what) {
    const Token first = next("a count or a list of " + what);
    if (is_integer(first.text) && (pos_ >= tokens_.size() || is_keyword(tokens_[pos_].text))) {
      const long n = std::strtol(first.text.c_str(), nullptr, 10);
      if (n < 1 || n > 100000) fail(first.line, "expected a number of " + what + " in [1, 100000], got " + first.text);
      std::vector<std::string> names;
      for (long i = 0; i < n; ++i) names.push_back(std::to_string(i));
      return names;
    }
    std::vector<std::string> names;
    std::unordered_set<std::string> seen;  // a linear search made 100,000 names 5e9 comparisons
    --pos_;
    while (pos_ < tokens_.size() && !is_keyword(tokens_[pos_].text)) {
      const Token& t = tokens_[pos_++];
      double ignored = 0;
      if (t.text == ":" || t.text == "*" || parse_number(t.text, &ignored))
        fail(t.line, "expected a count or a list of " + what + " names, got '" + t.text + "'");
      if (!seen.insert(t.text).second) fail(t.line, "the " + what + " name '" + t.text + "' appears twice");
      if (names.size() >= 100000) fail(t.line, "more than 100000 " + what);
      names.push_back(t.text);
    }
    return names;
  }

  void allocate(int line) {
    if (allocated_) return;
    if (m_.states.empty()) fail(line, "no `states:` line before this point");
    if (m_.actions.empty()) fail(line, "no `actions:` line before this point");
    if (m_.observations.empty()) fail(line, "no `observations:` line before this point");
    const double s = m_.num_states(), a = m_.num_actions(), o = m_.num_observations();
    if (a * s * s * o > kPomdpMaxEntries || a * s * s > kPomdpMaxEntries)
      fail(line, "the model is too large for the dense representation (" + std::to_string(m_.num_states()) +
                     " states, " + std::to_string(m_.num_actions()) + " actions, " +
                     std::to_string(m_.num_observations()) + " observations)");
    const int S = m_.num_states(), A = m_.num_actions(), O = m_.num_observations();
    m_.transition.assign(A, Eigen::MatrixXd::Zero(S, S));
    m_.observation.assign(A, Eigen::MatrixXd::Zero(S, O));
    m_.reward.assign(A, std::vector<Eigen::MatrixXd>(S, Eigen::MatrixXd::Zero(S, O)));
    transition_line_.assign(A, std::vector<int>(S, 0));
    observation_line_.assign(A, std::vector<int>(S, 0));
    allocated_ = true;
  }

  // A name, an index or `*`: the indices it stands for.
  std::vector<int> parse_ref(const std::vector<std::string>& names, const std::string& what) {
    const Token t = next("a" + std::string(what == "action" || what == "observation" ? "n " : " ") + what);
    const int n = static_cast<int>(names.size());
    std::vector<int> out;
    if (t.text == "*") {
      for (int i = 0; i < n; ++i) out.push_back(i);
      return out;
    }
    for (int i = 0; i < n; ++i)
      if (names[i] == t.text) return {i};
    if (is_integer(t.text)) {
      const long i = std::strtol(t.text.c_str(), nullptr, 10);
      if (i < n) return {static_cast<int>(i)};
    }
    fail(t.line, "expected " + what + " name, index in [0, " + std::to_string(n) + ") or *, got '" + t.text + "'");
  }

  double parse_value(bool probability, const std::string& context) {
    const Token t = next(context);
    double v = 0;
    if (!parse_number(t.text, &v)) fail(t.line, "expected " + context + ", got '" + t.text + "'");
    if (probability && (v < 0.0 || v > 1.0))
      fail(t.line, "expected " + context + " (a probability in [0, 1]), got " + t.text);
    return v;
  }

  // `count` numbers, row-major.
  std::vector<double> parse_values(long count, bool probability, const std::string& context) {
    std::vector<double> out;
    for (long k = 0; k < count; ++k)
      out.push_back(parse_value(probability,
                                std::to_string(count) + " numbers (" + context + "), number " + std::to_string(k + 1)));
    return out;
  }

  void parse_start() {
    const int start_token_line = tokens_[pos_].line;
    start_line_ = start_token_line;
    ++pos_;  // "start"
    const int S = m_.num_states();
    if (peek_is("include") || peek_is("exclude")) {
      const bool include = tokens_[pos_].text == "include";
      ++pos_;
      expect_colon();
      Eigen::VectorXd mark = Eigen::VectorXd::Zero(S);
      int listed = 0;
      while (pos_ < tokens_.size() && !is_keyword(tokens_[pos_].text)) {
        for (int s : parse_ref(m_.states, "state")) mark(s) = 1.0;
        ++listed;
      }
      if (listed == 0)
        fail(current_line(),
             "expected a list of states after `start " + std::string(include ? "include" : "exclude") + ":`");
      if (!include) mark = Eigen::VectorXd::Ones(S) - mark;
      if (mark.sum() == 0) fail(start_token_line, "`start exclude:` leaves no state to start in");
      m_.start = mark / mark.sum();
      return;
    }
    expect_colon();
    if (peek_is("uniform")) {
      ++pos_;
      m_.start = Eigen::VectorXd::Constant(S, 1.0 / S);
      return;
    }
    // A probability vector (S numbers), or a single state by name or index.
    size_t numbers = 0;
    double ignored = 0;
    while (pos_ + numbers < tokens_.size() && parse_number(tokens_[pos_ + numbers].text, &ignored)) ++numbers;
    if (numbers == 0 || (numbers == 1 && S > 1 && is_integer(tokens_[pos_].text))) {
      const std::vector<int> s = parse_ref(m_.states, "state");
      if (s.size() != 1) fail(start_token_line, "`start:` with * is written `start: uniform`");
      m_.start = Eigen::VectorXd::Zero(S);
      m_.start(s[0]) = 1.0;
      return;
    }
    const std::vector<double> p = parse_values(S, true, "the start distribution over the states");
    m_.start = Eigen::Map<const Eigen::VectorXd>(p.data(), S);
  }

  // T: and O: share one grammar: `X: a [: row-index [: column-index p]]`, with a row of
  // probabilities (or `uniform`, and `reset` for T) after a row index, and a matrix (or
  // `uniform`/`identity`) after the action alone.
  struct Table {
    const char* name;                         // "T" or "O"
    std::vector<Eigen::MatrixXd>* values;     // [a](row, column)
    std::vector<std::vector<int>>* lines;     // last line setting each (a, row)
    const std::vector<std::string>* columns;  // end states or observations
    const char* column_what;                  // "state" or "observation"
    bool allows_reset;
  };

  void parse_table(const Table& table) {
    const int line = tokens_[pos_].line;
    ++pos_;
    expect_colon();
    const int rows = m_.num_states(), cols = static_cast<int>(table.columns->size());
    const std::string name = table.name;
    const std::vector<int> acts = parse_ref(m_.actions, "action");
    auto set_row = [&](int a, int r, const std::function<double(int)>& value) {
      for (int c = 0; c < cols; ++c) (*table.values)[a](r, c) = value(c);
      (*table.lines)[a][r] = line;
    };
    if (peek_is(":")) {
      ++pos_;
      const std::vector<int> from = parse_ref(m_.states, "state");
      if (peek_is(":")) {
        ++pos_;
        const std::vector<int> to = parse_ref(*table.columns, table.column_what);
        const double p = parse_value(true, "a probability");
        for (int a : acts)
          for (int r : from) {
            for (int c : to) (*table.values)[a](r, c) = p;
            (*table.lines)[a][r] = line;
          }
        return;
      }
      std::vector<double> row;
      if (peek_is("uniform")) {
        ++pos_;
        row.assign(cols, 1.0 / cols);
      } else if (table.allows_reset && peek_is("reset")) {
        ++pos_;
        row.assign(m_.start.data(), m_.start.data() + cols);
      } else {
        row = parse_values(cols, true,
                           "a row of " + name + ": uniform" + (table.allows_reset ? ", reset" : "") +
                               " or one probability per " + table.column_what);
      }
      for (int a : acts)
        for (int r : from) set_row(a, r, [&](int c) { return row[c]; });
      return;
    }
    if (peek_is("uniform") || peek_is("identity")) {
      const Token t = tokens_[pos_++];
      const bool uniform = t.text == "uniform";
      if (!uniform && cols != rows)
        fail(t.line, "`identity` needs as many " + std::string(table.column_what) + "s as states (" +
                         std::to_string(cols) + " vs " + std::to_string(rows) + ")");
      for (int a : acts)
        for (int r = 0; r < rows; ++r)
          set_row(a, r, [&](int c) { return uniform ? 1.0 / cols : (r == c ? 1.0 : 0.0); });
      return;
    }
    const std::vector<double> mat =
        parse_values(static_cast<long>(rows) * cols, true,
                     "a" + std::string(name == "O" ? "n " : " ") + name + " matrix: uniform, identity or states x " +
                         table.column_what + "s probabilities");
    for (int a : acts)
      for (int r = 0; r < rows; ++r) set_row(a, r, [&](int c) { return mat[static_cast<size_t>(r) * cols + c]; });
  }

  void parse_transition() { parse_table({"T", &m_.transition, &transition_line_, &m_.states, "state", true}); }
  void parse_observation() {
    parse_table({"O", &m_.observation, &observation_line_, &m_.observations, "observation", false});
  }

  void parse_reward() {
    ++pos_;
    expect_colon();
    const int S = m_.num_states(), O = m_.num_observations();
    const std::vector<int> acts = parse_ref(m_.actions, "action");
    expect_colon();
    const std::vector<int> from = parse_ref(m_.states, "state");
    if (peek_is(":")) {
      ++pos_;
      const std::vector<int> to = parse_ref(m_.states, "state");
      if (peek_is(":")) {
        ++pos_;
        const std::vector<int> obs = parse_ref(m_.observations, "observation");
        const double v = parse_value(false, "a reward value");
        for (int a : acts)
          for (int s : from)
            for (int t : to)
              for (int o : obs) m_.reward[a][s](t, o) = v;
        return;
      }
      const std::vector<double> row = parse_values(O, false, "a row of R: one value per observation");
      for (int a : acts)
        for (int s : from)
          for (int t : to)
            for (int o = 0; o < O; ++o) m_.reward[a][s](t, o) = row[o];
      return;
    }
    const std::vector<double> mat =
        parse_values(static_cast<long>(S) * O, false, "an R matrix: end states x observations values");
    for (int a : acts)
      for (int s : from)
        for (int t = 0; t < S; ++t)
          for (int o = 0; o < O; ++o) m_.reward[a][s](t, o) = mat[static_cast<size_t>(t) * O + o];
  }

  void check_row(Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> row, int line, const std::string& what) {
    const double sum = row.sum();
    if (std::abs(sum - 1.0) > kPomdpSumTolerance) {
      if (line == 0) throw Error(name_ + ": " + what + " is never given (its probabilities sum to 0, expected 1)");
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.9g", sum);
      fail(line, what + " sums to " + buf + ", expected 1 (within " + std::to_string(kPomdpSumTolerance) + ")");
    }
    row /= sum;
  }

  void check_distributions() {
    Eigen::RowVectorXd start = m_.start.transpose();
    check_row(start, start_line_ ? start_line_ : 1, "the start distribution");
    m_.start = start.transpose();
    for (int a = 0; a < m_.num_actions(); ++a)
      for (int s = 0; s < m_.num_states(); ++s) {
        check_row(m_.transition[a].row(s), transition_line_[a][s],
                  "T for action '" + m_.actions[a] + "' from state '" + m_.states[s] + "'");
        check_row(m_.observation[a].row(s), observation_line_[a][s],
                  "O for action '" + m_.actions[a] + "' in end state '" + m_.states[s] + "'");
      }
  }

  std::vector<Token> tokens_;
  size_t pos_ = 0;
  std::string name_;
  PomdpModel m_;
  bool costs_ = false;
  bool allocated_ = false;
  bool entries_started_ = false;
  int start_line_ = 0;                                                // the `start:` line; 0 = the uniform default
  std::vector<std::vector<int>> transition_line_, observation_line_;  // last line setting a row; 0 = none
};

}  // namespace

Eigen::MatrixXd PomdpModel::expected_reward() const {
  const int S = num_states(), A = num_actions();
  Eigen::MatrixXd r(S, A);
  for (int a = 0; a < A; ++a)
    for (int s = 0; s < S; ++s)
      r(s, a) = (transition[a].row(s) * (observation[a].cwiseProduct(reward[a][s])).rowwise().sum())(0, 0);
  return r;
}

PomdpModel parse_pomdp(const std::string& text, const std::string& name) { return Parser(text, name).parse(); }

PomdpModel load_pomdp_file(const std::string& path) {
  // A model past the size limit is past the dense solvers too.
  return parse_pomdp(read_file(path, "POMDP file", kPomdpMaxFileBytes), path);
}

}  // namespace metarl
