<?xml version="1.0" encoding="UTF-8"?>
<!-- A road like the NGSIM US-101 section (docs/ngsim_import.md): 5 lanes x 3.45 m (the median spacing of the
     lane centres measured in the data), speed limit 29.06 m/s (65 mph). -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="freeway" from="start" to="end" numLanes="5" speed="29.06" width="3.45" priority="1"/>
</edges>
