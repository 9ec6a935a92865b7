// read_layout(): lane lengths and connections from a .net.xml, edge start offsets along the route
// (scenarios.md section 5). A small attribute scanner; netconvert's output is regular enough.
#include <cctype>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cavg/common/error.hpp"
#include "cavg/scenario/scenario.hpp"

namespace cavg::scenario {
namespace {

struct Tag {
  std::string name;
  std::map<std::string, std::string> attrs;
};

std::string unescape(const std::string& s) {
  if (s.find('&') == std::string::npos) return s;
  static const std::pair<const char*, char> kEnt[] = {
      {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
  std::string out;
  for (size_t i = 0; i < s.size();) {
    bool hit = false;
    if (s[i] == '&') {
      for (const auto& [ent, c] : kEnt) {
        const size_t n = std::char_traits<char>::length(ent);
        if (s.compare(i, n, ent) == 0) {
          out += c;
          i += n;
          hit = true;
          break;
        }
      }
    }
    if (!hit) out += s[i++];
  }
  return out;
}

/// Start tags named in `wanted`, in document order; comments and declarations are skipped.
std::vector<Tag> scan_tags(const std::string& xml, const std::set<std::string>& wanted,
                           const std::string& file) {
  std::vector<Tag> tags;
  size_t i = 0;
  while ((i = xml.find('<', i)) != std::string::npos) {
    if (xml.compare(i, 4, "<!--") == 0) {
      const size_t end = xml.find("-->", i + 4);
      if (end == std::string::npos) throw InputError(file + ": unterminated comment");
      i = end + 3;
      continue;
    }
    if (i + 1 < xml.size() && (xml[i + 1] == '?' || xml[i + 1] == '/' || xml[i + 1] == '!')) {
      ++i;
      continue;
    }
    size_t j = i + 1;
    while (j < xml.size() && !std::isspace(static_cast<unsigned char>(xml[j])) && xml[j] != '>' &&
           xml[j] != '/')
      ++j;
    Tag tag;
    tag.name = xml.substr(i + 1, j - i - 1);
    const bool keep = wanted.count(tag.name) > 0;
    // Attributes: name="value" (or 'value') until '>' outside quotes.
    for (;;) {
      while (j < xml.size() && std::isspace(static_cast<unsigned char>(xml[j]))) ++j;
      if (j >= xml.size()) throw InputError(file + ": unterminated tag <" + tag.name);
      if (xml[j] == '>' || xml[j] == '/') break;
      const size_t eq = xml.find('=', j);
      if (eq == std::string::npos || eq + 1 >= xml.size())
        throw InputError(file + ": malformed attribute in <" + tag.name);
      std::string name = xml.substr(j, eq - j);
      while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back())))
        name.pop_back();
      size_t q = eq + 1;
      while (q < xml.size() && std::isspace(static_cast<unsigned char>(xml[q]))) ++q;
      if (q >= xml.size() || (xml[q] != '"' && xml[q] != '\''))
        throw InputError(file + ": unquoted attribute '" + name + "' in <" + tag.name);
      const size_t close = xml.find(xml[q], q + 1);
      if (close == std::string::npos)
        throw InputError(file + ": unterminated attribute '" + name + "' in <" + tag.name);
      if (keep) tag.attrs[name] = unescape(xml.substr(q + 1, close - q - 1));
      j = close + 1;
    }
    if (keep) tags.push_back(std::move(tag));
    i = j;
  }
  return tags;
}

double to_double(const std::string& s, const std::string& file, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0') throw InputError(file + ": bad number '" + s + "' in " + what);
  return v;
}

/// Lane id "<edge>_<index>" -> edge id.
std::string edge_of_lane(const std::string& lane) {
  const size_t us = lane.rfind('_');
  return us == std::string::npos ? lane : lane.substr(0, us);
}
int index_of_lane(const std::string& lane) {
  const size_t us = lane.rfind('_');
  return us == std::string::npos ? 0 : std::atoi(lane.c_str() + us + 1);
}

struct Conn {
  std::string from, to, via;
  int from_lane = 0, to_lane = 0;
};

struct Net {
  std::string file;
  std::map<std::string, double> lane_len;
  std::vector<Conn> conns;

  double lane_length(const std::string& lane) const {
    auto it = lane_len.find(lane);
    if (it == lane_len.end()) throw InputError(file + ": no lane '" + lane + "'");
    return it->second;
  }

  /// The junction lanes from lane 0 of `a` to `b`: lane ids in driving order (possibly chained
  /// internal lanes), and their total length.
  std::vector<std::string> via_chain(const std::string& a, const std::string& b,
                                     double& len_m) const {
    const Conn* best = nullptr;
    for (const Conn& c : conns)
      if (c.from == a && c.to == b && c.from_lane == 0 && (!best || c.to_lane < best->to_lane))
        best = &c;
    if (!best) throw InputError(file + ": no connection from lane 0 of '" + a + "' to '" + b + "'");
    std::vector<std::string> chain;
    len_m = 0.0;
    std::string cur = best->via;
    while (!cur.empty() && chain.size() < 16) {
      chain.push_back(cur);
      len_m += lane_length(cur);
      const std::string e = edge_of_lane(cur);
      const int li = index_of_lane(cur);
      std::string next;
      for (const Conn& c : conns)
        if (c.from == e && c.from_lane == li && !c.via.empty()) next = c.via;
      cur = next;
    }
    return chain;
  }
};

}  // namespace

NetworkLayout read_layout(const std::string& net_xml, const ScenarioSpec& spec) {
  std::ifstream in(net_xml, std::ios::binary);
  if (!in) throw InputError("cannot read network file '" + net_xml + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();

  Net net;
  net.file = net_xml;
  NetworkLayout out;
  for (const Tag& t : scan_tags(text, {"lane", "connection"}, net_xml)) {
    if (t.name == "lane") {
      auto id = t.attrs.find("id"), len = t.attrs.find("length");
      if (id == t.attrs.end() || len == t.attrs.end())
        throw InputError(net_xml + ": <lane> without id or length");
      const double l = to_double(len->second, net_xml, "lane '" + id->second + "'");
      net.lane_len[id->second] = l;
      out.lane_length_m[id->second] = l;
      if (index_of_lane(id->second) == 0) out.edge_length_m[edge_of_lane(id->second)] = l;
    } else {
      Conn c;
      auto get = [&](const char* k) {
        auto it = t.attrs.find(k);
        return it == t.attrs.end() ? std::string() : it->second;
      };
      c.from = get("from");
      c.to = get("to");
      c.via = get("via");
      c.from_lane = std::atoi(get("fromLane").c_str());
      c.to_lane = std::atoi(get("toLane").c_str());
      net.conns.push_back(std::move(c));
    }
  }
  auto edge_len = [&](const std::string& e) {
    auto it = out.edge_length_m.find(e);
    if (it == out.edge_length_m.end()) throw InputError(net_xml + ": no edge '" + e + "'");
    return it->second;
  };
  // Offsets of the junction lanes between a and b, given where a starts. Every lane's connection
  // from a to b gets the offset of the lane-0 junction lane at the same depth of the chain.
  auto place_between = [&](const std::string& a, const std::string& b, double a_start_m) {
    double via_m = 0.0;
    const std::vector<std::string> chain = net.via_chain(a, b, via_m);
    double x = a_start_m + edge_len(a);
    for (const std::string& lane : chain) {
      out.edge_offset_m.emplace(edge_of_lane(lane), x);
      x += net.lane_length(lane);
    }
    for (const Conn& c : net.conns)
      if (c.from == a && c.to == b && !c.via.empty() && !chain.empty())
        out.edge_offset_m.emplace(edge_of_lane(c.via), a_start_m + edge_len(a));
    return a_start_m + edge_len(a) + via_m;  // start of b
  };

  const std::vector<std::string>& re = spec.route_edges;
  if (re.empty()) throw InputError(net_xml + ": scenario has no route edges");
  out.edge_offset_m[re[0]] = 0.0;
  double x = 0.0;
  for (size_t i = 0; i + 1 < re.size(); ++i) {
    x = place_between(re[i], re[i + 1], x);
    out.edge_offset_m[re[i + 1]] = x;
  }
  if (spec.closed) {
    out.total_length_m = place_between(re.back(), re.front(), x);
  } else {
    out.total_length_m = x + edge_len(re.back());
  }

  // Edges of other routes, measured from where they meet edges already placed.
  for (const RouteSpec& r : spec.routes) {
    const std::vector<std::string>& e = r.edges;
    size_t j = 0;
    while (j < e.size() && !out.edge_offset_m.count(e[j])) ++j;
    if (j == e.size()) continue;
    for (size_t i = j; i-- > 0;) {
      double via_m = 0.0;
      net.via_chain(e[i], e[i + 1], via_m);
      const double start = out.edge_offset_m.at(e[i + 1]) - via_m - edge_len(e[i]);
      out.edge_offset_m.emplace(e[i], start);
      place_between(e[i], e[i + 1], start);
    }
    for (size_t i = j; i + 1 < e.size(); ++i) {
      if (out.edge_offset_m.count(e[i + 1])) continue;
      out.edge_offset_m[e[i + 1]] = place_between(e[i], e[i + 1], out.edge_offset_m.at(e[i]));
    }
  }
  return out;
}

}  // namespace cavg::scenario
