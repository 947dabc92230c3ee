<?xml version="1.0" encoding="UTF-8"?>
<!-- 3 lanes x 3.5 m, speed limit 16.67 m/s (60 km/h). -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="highway" from="start" to="end" numLanes="3" speed="16.67" width="3.5" priority="1"/>
</edges>
