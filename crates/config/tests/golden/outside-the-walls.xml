<?xml version="1.0" encoding="UTF-8"?>
<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="33" />
  <entity xsi:type="AbstractRobot" id="robot1" positionId="vision" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <simulation fieldLength="6" fieldWidth="4">
    <place entity="robot1" x="-1" y="0" />
    <place entity="ball" x="2.99" y="0.5" />
  </simulation>
</application>
