<?xml version="1.0" encoding="UTF-8"?>
<!-- 1 lane x 3.5 m, 30 m/s. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="road" from="start" to="end" numLanes="1" speed="30.0" width="3.5" priority="1"/>
</edges>
