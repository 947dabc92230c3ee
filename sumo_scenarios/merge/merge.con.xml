<?xml version="1.0" encoding="UTF-8"?>
<!-- The ending lane merges into the right through lane; the through lanes continue. -->
<connections>
    <connection from="approach" to="main" fromLane="0" toLane="0"/>
    <connection from="approach" to="main" fromLane="1" toLane="0"/>
    <connection from="approach" to="main" fromLane="2" toLane="1"/>
</connections>
