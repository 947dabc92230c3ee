<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15 13:47:44 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="lanedrop.nod.xml"/>
        <edge-files value="lanedrop.edg.xml"/>
        <connection-files value="lanedrop.con.xml"/>
    </input>

    <output>
        <output-file value="lanedrop.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1600.00,0.00" origBoundary="0.00,0.00,1600.00,0.00" projParameter="!"/>

    <edge id=":n1_0" function="internal">
        <lane id=":n1_0_0" index="0" speed="30.00" length="8.24" width="3.50" shape="296.00,-8.75 298.48,-9.30 300.00,-10.50 301.52,-11.70 304.00,-12.25"/>
        <lane id=":n1_0_1" index="1" speed="30.00" length="8.24" width="3.50" shape="296.00,-8.75 304.00,-8.75"/>
        <lane id=":n1_0_2" index="2" speed="30.00" length="8.24" width="3.50" shape="296.00,-5.25 304.00,-5.25"/>
        <lane id=":n1_0_3" index="3" speed="30.00" length="8.24" width="3.50" shape="296.00,-1.75 304.00,-1.75"/>
    </edge>
    <edge id=":n2_0" function="internal">
        <lane id=":n2_0_0" index="0" speed="30.00" length="8.24" width="3.50" shape="696.00,-12.25 698.48,-11.70 700.00,-10.50 701.52,-9.30 704.00,-8.75"/>
        <lane id=":n2_0_1" index="1" speed="30.00" length="8.24" width="3.50" shape="696.00,-8.75 704.00,-8.75"/>
        <lane id=":n2_0_2" index="2" speed="30.00" length="8.24" width="3.50" shape="696.00,-5.25 704.00,-5.25"/>
        <lane id=":n2_0_3" index="3" speed="30.00" length="8.24" width="3.50" shape="696.00,-1.75 704.00,-1.75"/>
    </edge>

    <edge id="approach" from="n0" to="n1" priority="1">
        <lane id="approach_0" index="0" speed="30.00" length="296.00" width="3.50" shape="0.00,-8.75 296.00,-8.75"/>
        <lane id="approach_1" index="1" speed="30.00" length="296.00" width="3.50" shape="0.00,-5.25 296.00,-5.25"/>
        <lane id="approach_2" index="2" speed="30.00" length="296.00" width="3.50" shape="0.00,-1.75 296.00,-1.75"/>
    </edge>
    <edge id="auxiliary" from="n1" to="n2" priority="1">
        <lane id="auxiliary_0" index="0" speed="30.00" length="392.00" width="3.50" shape="304.00,-12.25 696.00,-12.25"/>
        <lane id="auxiliary_1" index="1" speed="30.00" length="392.00" width="3.50" shape="304.00,-8.75 696.00,-8.75"/>
        <lane id="auxiliary_2" index="2" speed="30.00" length="392.00" width="3.50" shape="304.00,-5.25 696.00,-5.25"/>
        <lane id="auxiliary_3" index="3" speed="30.00" length="392.00" width="3.50" shape="304.00,-1.75 696.00,-1.75"/>
    </edge>
    <edge id="exit" from="n2" to="n3" priority="1">
        <lane id="exit_0" index="0" speed="30.00" length="896.00" width="3.50" shape="704.00,-8.75 1600.00,-8.75"/>
        <lane id="exit_1" index="1" speed="30.00" length="896.00" width="3.50" shape="704.00,-5.25 1600.00,-5.25"/>
        <lane id="exit_2" index="2" speed="30.00" length="896.00" width="3.50" shape="704.00,-1.75 1600.00,-1.75"/>
    </edge>

    <junction id="n0" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-10.50"/>
    <junction id="n1" type="priority" x="300.00" y="0.00" incLanes="approach_0 approach_1 approach_2" intLanes=":n1_0_0 :n1_0_1 :n1_0_2 :n1_0_3" shape="304.00,0.00 304.00,-14.00 300.96,-13.09 299.04,-11.41 297.81,-10.76 296.00,-10.50 296.00,0.00">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="n2" type="priority" x="700.00" y="0.00" incLanes="auxiliary_0 auxiliary_1 auxiliary_2 auxiliary_3" intLanes=":n2_0_0 :n2_0_1 :n2_0_2 :n2_0_3" shape="704.00,0.00 704.00,-10.50 700.96,-11.41 699.04,-13.09 697.81,-13.74 696.00,-14.00 696.00,0.00">
        <request index="0" response="0010" foes="0010" cont="0"/>
        <request index="1" response="0000" foes="0001" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="n3" type="dead_end" x="1600.00" y="0.00" incLanes="exit_0 exit_1 exit_2" intLanes="" shape="1600.00,-10.50 1600.00,0.00"/>

    <connection from="approach" to="auxiliary" fromLane="0" toLane="0" via=":n1_0_0" dir="s" state="M"/>
    <connection from="approach" to="auxiliary" fromLane="0" toLane="1" via=":n1_0_1" dir="s" state="M"/>
    <connection from="approach" to="auxiliary" fromLane="1" toLane="2" via=":n1_0_2" dir="s" state="M"/>
    <connection from="approach" to="auxiliary" fromLane="2" toLane="3" via=":n1_0_3" dir="s" state="M"/>
    <connection from="auxiliary" to="exit" fromLane="0" toLane="0" via=":n2_0_0" dir="s" state="m"/>
    <connection from="auxiliary" to="exit" fromLane="1" toLane="0" keepClear="0" via=":n2_0_1" dir="s" state="M"/>
    <connection from="auxiliary" to="exit" fromLane="2" toLane="1" keepClear="0" via=":n2_0_2" dir="s" state="M"/>
    <connection from="auxiliary" to="exit" fromLane="3" toLane="2" keepClear="0" via=":n2_0_3" dir="s" state="M"/>

    <connection from=":n1_0" to="auxiliary" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0" to="auxiliary" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n1_0" to="auxiliary" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":n1_0" to="auxiliary" fromLane="3" toLane="3" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="1" toLane="0" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="2" toLane="1" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="3" toLane="2" dir="s" state="M"/>

</net>
