<?xml version="1.0" encoding="UTF-8"?>
<!-- Straight 1.5 km freeway: start and end node. Build the network with build.sh (netconvert). -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="start" x="0.0" y="0.0"/>
    <node id="end" x="1500.0" y="0.0"/>
</nodes>
