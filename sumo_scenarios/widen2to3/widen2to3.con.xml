<?xml version="1.0" encoding="UTF-8"?>
<!-- Through lanes continue straight (right edge continuous); the added left lane is fed from the left lane of
     the approach and ends into the lane to its right (the left lane of the exit). -->
<connections>
    <connection from="approach" to="widened" fromLane="0" toLane="0"/>
    <connection from="approach" to="widened" fromLane="1" toLane="1"/>
    <connection from="approach" to="widened" fromLane="1" toLane="2"/>
    <connection from="widened" to="exit" fromLane="0" toLane="0"/>
    <connection from="widened" to="exit" fromLane="1" toLane="1"/>
    <connection from="widened" to="exit" fromLane="2" toLane="1"/>
</connections>
