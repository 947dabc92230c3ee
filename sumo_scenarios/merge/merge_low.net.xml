<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-21 21:05:32 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="merge.nod.xml"/>
        <edge-files value="merge_low.edg.xml"/>
        <connection-files value="merge.con.xml"/>
    </input>

    <output>
        <output-file value="merge_low.net.xml"/>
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

    <edge id=":n1_0" function="internal">
        <lane id=":n1_0_0" index="0" speed="16.67" length="8.32" width="3.50" shape="596.00,-8.75 598.48,-8.20 600.00,-7.00 601.52,-5.80 604.00,-5.25"/>
        <lane id=":n1_0_1" index="1" speed="16.67" length="8.32" width="3.50" shape="596.00,-5.25 604.00,-5.25"/>
        <lane id=":n1_0_2" index="2" speed="16.67" length="8.32" width="3.50" shape="596.00,-1.75 604.00,-1.75"/>
    </edge>

    <edge id="approach" from="n0" to="n1" priority="1">
        <lane id="approach_0" index="0" speed="16.67" length="596.00" width="3.50" shape="0.00,-8.75 596.00,-8.75"/>
        <lane id="approach_1" index="1" speed="16.67" length="596.00" width="3.50" shape="0.00,-5.25 596.00,-5.25"/>
        <lane id="approach_2" index="2" speed="16.67" length="596.00" width="3.50" shape="0.00,-1.75 596.00,-1.75"/>
    </edge>
    <edge id="main" from="n1" to="n2" priority="1">
        <lane id="main_0" index="0" speed="16.67" length="1396.00" width="3.50" shape="604.00,-5.25 2000.00,-5.25"/>
        <lane id="main_1" index="1" speed="16.67" length="1396.00" width="3.50" shape="604.00,-1.75 2000.00,-1.75"/>
    </edge>

    <junction id="n0" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-10.50"/>
    <junction id="n1" type="priority" x="600.00" y="0.00" incLanes="approach_0 approach_1 approach_2" intLanes=":n1_0_0 :n1_0_1 :n1_0_2" shape="604.00,0.00 604.00,-7.00 600.96,-7.91 599.04,-9.59 597.81,-10.24 596.00,-10.50 596.00,0.00">
        <request index="0" response="010" foes="010" cont="0"/>
        <request index="1" response="000" foes="001" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="n2" type="dead_end" x="2000.00" y="0.00" incLanes="main_0 main_1" intLanes="" shape="2000.00,-7.00 2000.00,0.00"/>

    <connection from="approach" to="main" fromLane="0" toLane="0" via=":n1_0_0" dir="s" state="m"/>
    <connection from="approach" to="main" fromLane="1" toLane="0" keepClear="0" via=":n1_0_1" dir="s" state="M"/>
    <connection from="approach" to="main" fromLane="2" toLane="1" keepClear="0" via=":n1_0_2" dir="s" state="M"/>

    <connection from=":n1_0" to="main" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0" to="main" fromLane="1" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0" to="main" fromLane="2" toLane="1" dir="s" state="M"/>

</net>
