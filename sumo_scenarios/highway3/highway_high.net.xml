<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13 03:46:47 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="highway.nod.xml"/>
        <edge-files value="highway_high.edg.xml"/>
    </input>

    <output>
        <output-file value="highway_high.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</configuration>
-->

<net version="1.9" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,2000.00,0.00" origBoundary="0.00,0.00,2000.00,0.00" projParameter="!"/>

    <edge id="highway" from="start" to="end" priority="1">
        <lane id="highway_0" index="0" speed="30.56" length="2000.00" width="3.50" shape="0.00,-8.75 2000.00,-8.75"/>
        <lane id="highway_1" index="1" speed="30.56" length="2000.00" width="3.50" shape="0.00,-5.25 2000.00,-5.25"/>
        <lane id="highway_2" index="2" speed="30.56" length="2000.00" width="3.50" shape="0.00,-1.75 2000.00,-1.75"/>
    </edge>

    <junction id="end" type="dead_end" x="2000.00" y="0.00" incLanes="highway_0 highway_1 highway_2" intLanes="" shape="2000.00,-10.50 2000.00,0.00"/>
    <junction id="start" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-10.50"/>

</net>
