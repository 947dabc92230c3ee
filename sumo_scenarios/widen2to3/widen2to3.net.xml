<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-21 20:28:51 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="widen2to3.nod.xml"/>
        <edge-files value="widen2to3.edg.xml"/>
        <connection-files value="widen2to3.con.xml"/>
    </input>

    <output>
        <output-file value="widen2to3.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,6.00,1265.04,801.49" origBoundary="0.00,6.00,1265.04,801.49" projParameter="!"/>

    <edge id=":n1_0" function="internal">
        <lane id=":n1_0_0" index="0" speed="16.67" length="8.24" width="3.00" shape="146.00,1.50 154.00,1.50"/>
        <lane id=":n1_0_1" index="1" speed="16.67" length="8.24" width="3.00" shape="146.00,4.50 154.00,4.50"/>
        <lane id=":n1_0_2" index="2" speed="16.67" length="8.24" width="3.00" shape="146.00,4.50 148.45,4.97 150.00,6.00 151.55,7.03 154.00,7.50"/>
    </edge>
    <edge id=":n2_0" function="internal">
        <lane id=":n2_0_0" index="0" speed="16.67" length="8.24" width="3.00" shape="422.22,88.41 428.34,93.55"/>
        <lane id=":n2_0_1" index="1" speed="16.67" length="8.24" width="3.00" shape="420.29,90.70 426.42,95.85"/>
        <lane id=":n2_0_2" index="2" speed="16.67" length="8.24" width="3.00" shape="418.36,93.00 420.54,94.22 422.39,94.43 424.24,94.63 426.42,95.85"/>
    </edge>

    <edge id="approach" from="n0" to="n1" priority="1">
        <lane id="approach_0" index="0" speed="16.67" length="146.00" width="3.00" shape="0.00,1.50 146.00,1.50"/>
        <lane id="approach_1" index="1" speed="16.67" length="146.00" width="3.00" shape="0.00,4.50 146.00,4.50"/>
    </edge>
    <edge id="exit" from="n2" to="n3" priority="1">
        <lane id="exit_0" index="0" speed="16.67" length="1096.00" width="3.00" shape="428.34,93.55 1267.93,798.04"/>
        <lane id="exit_1" index="1" speed="16.67" length="1096.00" width="3.00" shape="426.42,95.85 1266.00,800.34"/>
    </edge>
    <edge id="widened" from="n1" to="n2" priority="1" shape="150.00,9.00 210.00,9.00 230.30,9.71 250.50,11.83 270.50,15.36 290.21,20.27 309.53,26.55 328.36,34.16 346.62,43.06 364.21,53.22 381.05,64.58 397.05,77.08 420.46,96.72">
        <lane id="widened_0" index="0" speed="16.67" length="288.82" width="3.00" shape="154.00,1.50 210.13,1.50 230.82,2.22 251.54,4.40 272.06,8.02 292.28,13.06 312.10,19.50 331.41,27.30 350.14,36.43 368.19,46.86 385.46,58.51 401.77,71.25 422.22,88.41"/>
        <lane id="widened_1" index="1" speed="16.67" length="288.82" width="3.00" shape="154.00,4.50 210.08,4.50 230.61,5.22 251.13,7.37 271.44,10.96 291.45,15.94 311.07,22.32 330.19,30.05 348.73,39.08 366.60,49.40 383.70,60.94 399.88,73.58 420.29,90.70"/>
        <lane id="widened_2" index="2" speed="16.67" length="288.82" width="3.00" shape="154.00,7.50 210.03,7.50 230.40,8.21 250.71,10.34 270.81,13.89 290.62,18.83 310.04,25.14 328.97,32.79 347.32,41.73 365.01,51.95 381.93,63.37 397.99,75.91 418.36,93.00"/>
    </edge>

    <junction id="n0" type="dead_end" x="0.00" y="6.00" incLanes="" intLanes="" shape="0.00,6.00 0.00,0.00"/>
    <junction id="n1" type="priority" x="150.00" y="6.00" incLanes="approach_0 approach_1" intLanes=":n1_0_0 :n1_0_1 :n1_0_2" shape="154.00,9.00 154.00,0.00 146.00,0.00 146.00,6.00 149.02,6.78 150.98,8.22 152.22,8.78">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="n2" type="priority" x="422.39" y="94.43" incLanes="widened_0 widened_1 widened_2" intLanes=":n2_0_0 :n2_0_1 :n2_0_2" shape="425.45,97.00 429.31,92.40 423.18,87.26 417.40,94.15 420.21,95.50 422.64,95.65 423.95,96.03">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="100" foes="100" cont="0"/>
        <request index="2" response="000" foes="010" cont="0"/>
    </junction>
    <junction id="n3" type="dead_end" x="1265.04" y="801.49" incLanes="exit_0 exit_1" intLanes="" shape="1268.90,796.89 1265.04,801.49"/>

    <connection from="approach" to="widened" fromLane="0" toLane="0" via=":n1_0_0" dir="s" state="M"/>
    <connection from="approach" to="widened" fromLane="1" toLane="1" via=":n1_0_1" dir="s" state="M"/>
    <connection from="approach" to="widened" fromLane="1" toLane="2" via=":n1_0_2" dir="s" state="M"/>
    <connection from="widened" to="exit" fromLane="0" toLane="0" via=":n2_0_0" dir="s" state="M"/>
    <connection from="widened" to="exit" fromLane="1" toLane="1" via=":n2_0_1" dir="s" state="m"/>
    <connection from="widened" to="exit" fromLane="2" toLane="1" via=":n2_0_2" dir="s" state="M"/>

    <connection from=":n1_0" to="widened" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0" to="widened" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n1_0" to="widened" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="2" toLane="1" dir="s" state="M"/>

</net>
