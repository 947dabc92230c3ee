<?xml version="1.0" encoding="UTF-8"?>
<!-- Through lanes continue straight; the rightmost lane of "taper" ends into the rightmost lane of "exit". -->
<connections>
    <connection from="approach" to="taper" fromLane="0" toLane="0"/>
    <connection from="approach" to="taper" fromLane="1" toLane="1"/>
    <connection from="approach" to="taper" fromLane="2" toLane="2"/>
    <connection from="approach" to="taper" fromLane="3" toLane="3"/>
    <connection from="taper" to="exit" fromLane="0" toLane="0"/>
    <connection from="taper" to="exit" fromLane="1" toLane="0"/>
    <connection from="taper" to="exit" fromLane="2" toLane="1"/>
    <connection from="taper" to="exit" fromLane="3" toLane="2"/>
</connections>
