<?xml version="1.0" encoding="UTF-8"?>
<!-- A straight 3-lane road that gains a fourth lane on the right for 400 m (an auxiliary lane) and loses it again. -->
<nodes>
    <node id="n0" x="0.00" y="0.00"/>
    <node id="n1" x="300.00" y="0.00"/>
    <node id="n2" x="700.00" y="0.00"/>
    <node id="n3" x="1600.00" y="0.00"/>
</nodes>
