<?xml version="1.0" encoding="UTF-8"?>
<application name="broken" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="33" />
  <entity xsi:type="Entity" id="ball" positionId="fusionA" />
  <sensor xsi:type="AverageSensorFusion" id="fusionA" managedEntityId="ball" period="10">
    <fusionedSensorId>vision</fusionedSensorId>
    <fusionedSensorId>fusionB</fusionedSensorId>
  </sensor>
  <sensor xsi:type="FashionSensorFusion" id="fusionB" managedEntityId="ball" checkThreshold="50" period="10">
    <fusionedSensorId>predictor</fusionedSensorId>
  </sensor>
  <sensor xsi:type="PredictionSensor" id="predictor" managedEntityId="ball" referenceSensorId="fusionA" period="10" />
</application>
