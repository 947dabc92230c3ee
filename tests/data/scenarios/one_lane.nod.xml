<?xml version="1.0" encoding="UTF-8"?>
<!-- A 500 m single-lane road for the bad-input tests: too few lanes for a lane exchange. build.sh rebuilds
     one_lane.net.xml with netconvert. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="start" x="0.0" y="0.0"/>
    <node id="end" x="500.0" y="0.0"/>
</nodes>
