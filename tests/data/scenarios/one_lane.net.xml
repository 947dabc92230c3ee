<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15 11:07:24 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="one_lane.nod.xml"/>
        <edge-files value="one_lane.edg.xml"/>
    </input>

    <output>
        <output-file value="one_lane.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,500.00,0.00" origBoundary="0.00,0.00,500.00,0.00" projParameter="!"/>

    <edge id="road" from="start" to="end" priority="1">
        <lane id="road_0" index="0" speed="30.00" length="500.00" width="3.50" shape="0.00,-1.75 500.00,-1.75"/>
    </edge>

    <junction id="end" type="dead_end" x="500.00" y="0.00" incLanes="road_0" intLanes="" shape="500.00,-3.50 500.00,0.00"/>
    <junction id="start" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-3.50"/>

</net>
