<?xml version="1.0" encoding="UTF-8"?>
<!-- Through lanes continue straight; the auxiliary lane starts from the right lane and ends into it. -->
<connections>
    <connection from="approach" to="auxiliary" fromLane="0" toLane="1"/>
    <connection from="approach" to="auxiliary" fromLane="0" toLane="0"/>
    <connection from="approach" to="auxiliary" fromLane="1" toLane="2"/>
    <connection from="approach" to="auxiliary" fromLane="2" toLane="3"/>
    <connection from="auxiliary" to="exit" fromLane="0" toLane="0"/>
    <connection from="auxiliary" to="exit" fromLane="1" toLane="0"/>
    <connection from="auxiliary" to="exit" fromLane="2" toLane="1"/>
    <connection from="auxiliary" to="exit" fromLane="3" toLane="2"/>
</connections>
