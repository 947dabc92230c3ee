<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15 11:02:46 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="us101like.nod.xml"/>
        <edge-files value="us101like.edg.xml"/>
    </input>

    <output>
        <output-file value="us101like.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1500.00,0.00" origBoundary="0.00,0.00,1500.00,0.00" projParameter="!"/>

    <edge id="freeway" from="start" to="end" priority="1">
        <lane id="freeway_0" index="0" speed="29.06" length="1500.00" width="3.45" shape="0.00,-15.53 1500.00,-15.53"/>
        <lane id="freeway_1" index="1" speed="29.06" length="1500.00" width="3.45" shape="0.00,-12.07 1500.00,-12.07"/>
        <lane id="freeway_2" index="2" speed="29.06" length="1500.00" width="3.45" shape="0.00,-8.62 1500.00,-8.62"/>
        <lane id="freeway_3" index="3" speed="29.06" length="1500.00" width="3.45" shape="0.00,-5.18 1500.00,-5.18"/>
        <lane id="freeway_4" index="4" speed="29.06" length="1500.00" width="3.45" shape="0.00,-1.72 1500.00,-1.72"/>
    </edge>

    <junction id="end" type="dead_end" x="1500.00" y="0.00" incLanes="freeway_0 freeway_1 freeway_2 freeway_3 freeway_4" intLanes="" shape="1500.00,-17.25 1500.00,0.00"/>
    <junction id="start" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-17.25"/>

</net>
