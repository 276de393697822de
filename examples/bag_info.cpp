// bag_info — what a recording holds, as one JSON object: the container format, time range,
// message count, compressions and topics (name, type, count, serialization; sorted by name).
//
//   bag_info BAG        BAG = .bag (ROS 1), .db3 / rosbag2 folder / metadata.yaml (ROS 2), .mcap
//
// Exit codes: 0 ok; 1 unreadable or malformed bag (the reason, with file and offset, on stderr);
// 2 bad arguments.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "common/bag_args.hpp"
#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/io/bag/bag_reader.hpp"

using namespace lidarloc;

int main(int argc, char** argv) {
  cli::Args args(argc, argv, "bag_info BAG", {});
  if (args.ok() && args.positional().size() != 1) args.set_error("exactly one BAG is needed");
  if (!args.ok()) return args.fail();
  const std::string path = args.positional().front();
  auto opened = BagReader::open(path);
  if (!opened.ok()) {
    std::fprintf(stderr, "bag_info: %s\n", opened.error_message().c_str());
    return 1;
  }
  const BagReader& bag = opened.value();
  std::vector<const BagTopic*> topics;
  for (const BagTopic& t : bag.topics()) topics.push_back(&t);
  std::stable_sort(topics.begin(), topics.end(), [](const BagTopic* a, const BagTopic* b) { return a->name < b->name; });
  std::string list = "[";
  for (const BagTopic* t : topics) {
    cli::JsonLine j;
    j.add("name", t->name).add("type", t->type).add("count", static_cast<unsigned long long>(t->count))
        .add("serialization", t->serialization);
    list += (list.size() > 1 ? ", " : "") + j.str();
  }
  list += "]";
  std::string comp = "[";
  for (const std::string& c : bag.compression()) {
    if (comp.size() > 1) comp += ", ";
    cli::append_json_string(comp, c);
  }
  comp += "]";
  cli::JsonLine out;
  out.add("file", path)
      .add("format", to_string(bag.format()))
      .add_raw("start", cli::json_seconds(bag.start_ns()))
      .add_raw("end", cli::json_seconds(bag.end_ns()))
      .add_raw("duration", cli::json_seconds(bag.end_ns() - bag.start_ns()))
      .add("messages", static_cast<unsigned long long>(bag.message_count()))
      .add_raw("compression", comp)
      .add_raw("topics", list);
  std::printf("%s\n", out.str().c_str());
  return 0;
}
