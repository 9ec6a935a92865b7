// read_layout(): lane lengths and connections from a .net.xml, edge start offsets along the route
// (scenarios.md section 5). The XML is read with pugixml.
#include <pugixml.hpp>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cavg/common/error.hpp"
#include "cavg/scenario/scenario.hpp"

namespace cavg::scenario {
namespace {

/// A <lane> or <connection> element of the network, with the attributes read below.
struct Tag {
  std::string name;
  std::map<std::string, std::string> attrs;
};

/// The <lane> and <connection> elements of a .net.xml text, in document order (pugixml; entities
/// decoded). InputError naming `file` and the offset for malformed XML.
std::vector<Tag> lanes_and_connections(const std::string& xml, const std::string& file) {
  pugi::xml_document doc;
  const pugi::xml_parse_result parsed = doc.load_buffer(xml.data(), xml.size());
  if (!parsed)
    throw InputError(file + ": malformed XML at offset " + std::to_string(parsed.offset) + ": " +
                     parsed.description());
  struct Collect : pugi::xml_tree_walker {
    std::vector<Tag> tags;
    bool for_each(pugi::xml_node& node) override {
      if (node.type() != pugi::node_element) return true;
      const std::string name = node.name();
      if (name != "lane" && name != "connection") return true;
      Tag tag{name, {}};
      for (const pugi::xml_attribute& a : node.attributes()) tag.attrs[a.name()] = a.value();
      tags.push_back(std::move(tag));
      return true;
    }
  } collect;
  doc.traverse(collect);
  return std::move(collect.tags);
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

/// The lanes and connections of `net_xml`: lane lengths into `out` (lane_length_m and
/// edge_length_m) and `net`.
void read_net(const std::string& net_xml, Net& net, NetworkLayout& out) {
  std::ifstream in(net_xml, std::ios::binary);
  if (!in) throw InputError("cannot read network file '" + net_xml + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();

  net.file = net_xml;
  for (const Tag& t : lanes_and_connections(text, net_xml)) {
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
}

}  // namespace

NetworkLayout read_layout(const std::string& net_xml, const ScenarioSpec& spec) {
  Net net;
  NetworkLayout out;
  read_net(net_xml, net, out);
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
