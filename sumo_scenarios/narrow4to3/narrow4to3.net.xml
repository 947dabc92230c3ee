<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-21 20:28:51 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="narrow4to3.nod.xml"/>
        <edge-files value="narrow4to3.edg.xml"/>
        <connection-files value="narrow4to3.con.xml"/>
    </input>

    <output>
        <output-file value="narrow4to3.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,-969.93,1624.30,0.00" origBoundary="0.00,-969.93,1624.30,0.00" projParameter="!"/>

    <edge id=":n1_0" function="internal">
        <lane id=":n1_0_0" index="0" speed="25.00" length="0.28" width="3.20" shape="249.80,-11.20 250.00,-11.20"/>
        <lane id=":n1_0_1" index="1" speed="25.00" length="0.28" width="3.20" shape="249.80,-8.00 250.06,-8.00"/>
        <lane id=":n1_0_2" index="2" speed="25.00" length="0.28" width="3.20" shape="249.80,-4.80 250.11,-4.80"/>
        <lane id=":n1_0_3" index="3" speed="25.00" length="0.28" width="3.20" shape="249.80,-1.60 250.17,-1.60"/>
    </edge>
    <edge id=":n2_0" function="internal">
        <lane id=":n2_0_0" index="0" speed="25.00" length="8.13" width="3.20" shape="447.73,-45.45 450.18,-45.76 451.96,-45.23 453.74,-44.72 456.15,-45.11"/>
        <lane id=":n2_0_1" index="1" speed="25.00" length="8.13" width="3.20" shape="448.77,-42.43 456.15,-45.11"/>
        <lane id=":n2_0_2" index="2" speed="25.00" length="8.13" width="3.20" shape="449.82,-39.40 457.30,-42.12"/>
        <lane id=":n2_0_3" index="3" speed="25.00" length="8.13" width="3.20" shape="450.86,-36.37 458.45,-39.14"/>
    </edge>

    <edge id="approach" from="n0" to="n1" priority="1">
        <lane id="approach_0" index="0" speed="25.00" length="249.80" width="3.20" shape="0.00,-11.20 249.80,-11.20"/>
        <lane id="approach_1" index="1" speed="25.00" length="249.80" width="3.20" shape="0.00,-8.00 249.80,-8.00"/>
        <lane id="approach_2" index="2" speed="25.00" length="249.80" width="3.20" shape="0.00,-4.80 249.80,-4.80"/>
        <lane id="approach_3" index="3" speed="25.00" length="249.80" width="3.20" shape="0.00,-1.60 249.80,-1.60"/>
    </edge>
    <edge id="exit" from="n2" to="n3" priority="1" shape="455.21,-36.18 474.76,-43.69 494.04,-51.87 513.02,-60.72 531.68,-70.23 550.00,-80.38 567.95,-91.17 585.52,-102.58 602.67,-114.59 619.40,-127.19 635.67,-140.37 1624.30,-969.93">
        <lane id="exit_0" index="0" speed="25.00" length="1494.32" width="3.20" shape="456.15,-45.11 471.76,-51.11 490.79,-59.18 509.51,-67.91 527.92,-77.29 546.00,-87.31 563.71,-97.96 581.05,-109.21 597.97,-121.06 614.47,-133.50 630.58,-146.54 1619.16,-976.06"/>
        <lane id="exit_1" index="1" speed="25.00" length="1494.32" width="3.20" shape="457.30,-42.12 472.96,-48.14 492.09,-56.26 510.92,-65.03 529.43,-74.47 547.60,-84.54 565.41,-95.24 582.84,-106.56 599.85,-118.47 616.44,-130.97 632.62,-144.07 1621.21,-973.61"/>
        <lane id="exit_2" index="2" speed="25.00" length="1494.32" width="3.20" shape="458.45,-39.14 474.16,-45.17 493.39,-53.33 512.32,-62.16 530.93,-71.64 549.20,-81.77 567.10,-92.53 584.63,-103.91 601.73,-115.88 618.41,-128.45 634.65,-141.60 1623.27,-971.16"/>
    </edge>
    <edge id="taper" from="n1" to="n2" priority="1" shape="250.00,0.00 270.94,-0.37 291.85,-1.46 312.72,-3.29 333.50,-5.84 354.19,-9.12 374.75,-13.11 395.15,-17.82 415.38,-23.24 435.41,-29.37 455.21,-36.18">
        <lane id="taper_0" index="0" speed="25.00" length="203.17" width="3.20" shape="250.00,-11.20 270.55,-11.56 291.07,-12.63 311.55,-14.43 331.94,-16.93 352.25,-20.15 372.42,-24.07 392.44,-28.69 412.29,-34.01 431.95,-40.02 447.73,-45.45"/>
        <lane id="taper_1" index="1" speed="25.00" length="203.17" width="3.20" shape="250.06,-8.00 270.66,-8.37 291.29,-9.44 311.88,-11.25 332.39,-13.76 352.80,-17.00 373.09,-20.94 393.21,-25.58 413.17,-30.93 432.94,-36.98 448.77,-42.43"/>
        <lane id="taper_2" index="2" speed="25.00" length="203.17" width="3.20" shape="250.11,-4.80 270.77,-5.17 291.52,-6.25 312.22,-8.06 332.83,-10.59 353.36,-13.85 373.75,-17.81 393.99,-22.48 414.06,-27.85 433.93,-33.94 449.82,-39.40"/>
        <lane id="taper_3" index="3" speed="25.00" length="203.17" width="3.20" shape="250.17,-1.60 270.88,-1.97 291.74,-3.06 312.55,-4.88 333.28,-7.42 353.91,-10.70 374.42,-14.68 394.76,-19.37 414.94,-24.78 434.92,-30.89 450.86,-36.37"/>
    </edge>

    <junction id="n0" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-12.80"/>
    <junction id="n1" type="priority" x="250.00" y="0.00" incLanes="approach_0 approach_1 approach_2 approach_3" intLanes=":n1_0_0 :n1_0_1 :n1_0_2 :n1_0_3" shape="250.20,-0.00 249.97,-12.80 249.80,-12.80 249.80,0.00">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="n2" type="priority" x="455.21" y="-36.18" incLanes="taper_0 taper_1 taper_2 taper_3" intLanes=":n2_0_0 :n2_0_1 :n2_0_2 :n2_0_3" shape="459.02,-37.64 455.58,-46.61 452.55,-46.33 451.41,-46.73 450.27,-47.14 448.94,-47.31 447.21,-46.97 451.38,-34.86">
        <request index="0" response="0010" foes="0010" cont="0"/>
        <request index="1" response="0000" foes="0001" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="n3" type="dead_end" x="1624.30" y="-969.93" incLanes="exit_0 exit_1 exit_2" intLanes="" shape="1618.13,-977.28 1624.30,-969.93"/>

    <connection from="approach" to="taper" fromLane="0" toLane="0" via=":n1_0_0" dir="s" state="M"/>
    <connection from="approach" to="taper" fromLane="1" toLane="1" via=":n1_0_1" dir="s" state="M"/>
    <connection from="approach" to="taper" fromLane="2" toLane="2" via=":n1_0_2" dir="s" state="M"/>
    <connection from="approach" to="taper" fromLane="3" toLane="3" via=":n1_0_3" dir="s" state="M"/>
    <connection from="taper" to="exit" fromLane="0" toLane="0" via=":n2_0_0" dir="s" state="m"/>
    <connection from="taper" to="exit" fromLane="1" toLane="0" keepClear="0" via=":n2_0_1" dir="s" state="M"/>
    <connection from="taper" to="exit" fromLane="2" toLane="1" keepClear="0" via=":n2_0_2" dir="s" state="M"/>
    <connection from="taper" to="exit" fromLane="3" toLane="2" keepClear="0" via=":n2_0_3" dir="s" state="M"/>

    <connection from=":n1_0" to="taper" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0" to="taper" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n1_0" to="taper" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":n1_0" to="taper" fromLane="3" toLane="3" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="1" toLane="0" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="2" toLane="1" dir="s" state="M"/>
    <connection from=":n2_0" to="exit" fromLane="3" toLane="2" dir="s" state="M"/>

</net>
