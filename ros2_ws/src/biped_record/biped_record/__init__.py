"""The record of a run, without ROS: topics, codecs, writer, reader, summary, measures."""
